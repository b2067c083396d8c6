"""Many independent problems at once: ``solve_many`` (the compiled fast path, one call).

All problems are validated by one vectorised pass over the concatenated bearings, then the
compiled kernel of :mod:`npoint.kernels` (C of Eq. (9), 8-point start, damped Newton, the
error-bounded certificate, cheirality) runs over the whole batch, on ``workers`` threads.
Problems whose certificate does not close are finished one by one by :func:`npoint.solve`
(its escalation: the numpy certificate with the tiny SDP, a second start, the full SDP), so
the per-problem results are those of ``solve``. The result is a :class:`BatchResult`: arrays
for the whole batch at once, and an :class:`~npoint.estimate.Estimate` per problem built
when it is first accessed.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence

import numpy as np

from . import fastpath
from .estimate import Estimate
from .geometry import normalize_bearings
from .problem import MIN_POINTS, check_weights
from .solver import PURE_ROTATION_THRESHOLD, check_init, estimate_from_kernel, solve


class BatchResult(Sequence):
    """The results of :func:`solve_many`, in input order.

    Arrays over the batch: ``R`` (B, 3, 3), ``t`` (B, 3), ``cost`` (B,) (Eq. (7)),
    ``certified`` (B,) and ``path`` (list). ``result[i]`` is the :class:`Estimate` of problem
    i (what ``npoint.solve`` returns for it); it is built on first access and cached.
    """

    def __init__(self, out: fastpath.BatchOutput, escalated: dict,
                 pure_rotation_threshold: float, seconds_per_problem: float):
        self._out, self._prt = out, pure_rotation_threshold
        self._cache: dict[int, Estimate] = dict(escalated)
        self._dt = seconds_per_problem
        self.R, self.t = out.R.copy(), out.t.copy()
        self.cost = out.col("COST") * out.col("SCALE")
        self.certified = out.col("OK") > 0
        self.path = ["fast-batch"] * len(self.cost)
        for i, est in escalated.items():
            self.R[i], self.t[i], self.cost[i] = est.R, est.t, est.cost
            self.certified[i], self.path[i] = est.certified, est.path

    def __len__(self) -> int:
        return len(self.cost)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = range(len(self))[i]
        if i not in self._cache:
            self._cache[i] = estimate_from_kernel(
                self._out, i, fastpath.certificate_dict(self._out, i), self._prt,
                {"total": self._dt, "batched": True}, "fast-batch")
        return self._cache[i]

    def __repr__(self) -> str:
        return (f"BatchResult({len(self)} problems, {int(self.certified.sum())} certified, "
                f"{sum(p != 'fast-batch' for p in self.path)} escalated)")


def _concat(f1s, f2s, weights):
    """Validated concatenated bearings, weights and row offsets; errors name the problem."""
    if len(f1s) != len(f2s):
        raise ValueError(f"f1s has {len(f1s)} problems, f2s has {len(f2s)}")
    if len(f1s) == 0:
        raise ValueError("no problems given")
    if isinstance(f1s, np.ndarray) and isinstance(f2s, np.ndarray) and f1s.ndim == 3:
        if f1s.shape != f2s.shape:
            raise ValueError(f"f1s and f2s have different shapes {f1s.shape}, {f2s.shape}")
        if f1s.shape[-1] != 3:
            raise ValueError(f"f1s must have shape (B, N, 3), got {f1s.shape}")
        A, B = f1s.reshape(-1, 3), f2s.reshape(-1, 3)
        sizes = np.full(len(f1s), f1s.shape[1])
    else:
        A1 = [a if type(a) is np.ndarray else np.asarray(a) for a in f1s]
        B1 = [b if type(b) is np.ndarray else np.asarray(b) for b in f2s]
        shapes = [a.shape for a in A1]
        if shapes != [b.shape for b in B1] or any(len(s) != 2 or s[1] != 3 for s in shapes):
            for i, (a, b) in enumerate(zip(A1, B1, strict=True)):
                normalize_bearings(a, f"f1s[{i}]")
                normalize_bearings(b, f"f2s[{i}]")
                if a.shape != b.shape:
                    raise ValueError(f"problem {i}: f1 and f2 have different shapes")
        sizes = np.fromiter((s[0] for s in shapes), dtype=np.int64, count=len(shapes))
        A, B = np.concatenate(A1), np.concatenate(B1)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    try:
        if A.dtype != np.float64 or B.dtype != np.float64:  # the kernel normalises floats
            A, B = normalize_bearings(A, "f1s"), normalize_bearings(B, "f2s")
        W = np.ones(len(A)) if weights is None else np.concatenate(
            [np.asarray(w, dtype=float).reshape(-1) for w in weights])
        if len(W) != len(A) or not np.all(np.isfinite(W)) or np.any(W < 0):
            raise ValueError
    except (ValueError, TypeError):  # find the problem and say what is wrong with it
        for i in range(len(sizes)):
            normalize_bearings(f1s[i], f"f1s[{i}]")
            normalize_bearings(f2s[i], f"f2s[{i}]")
            if weights is not None:
                check_weights(weights[i], int(sizes[i]))
        raise
    positive = np.concatenate([[0], np.cumsum(W > 0)])
    active = positive[offsets[1:]] - positive[offsets[:-1]]
    bad = np.flatnonzero(active < MIN_POINTS)
    if len(bad):
        i = int(bad[0])
        raise ValueError(f"problem {i}: need at least {MIN_POINTS} correspondences with "
                         f"positive weight, got {int(active[i])}")
    return A, B, W, offsets


def solve_many(
    f1s,
    f2s,
    weights=None,
    *,
    workers: int = 1,
    chunk: int = 5000,
    executor=None,
    progress: bool = False,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
    init=None,
) -> BatchResult:
    """Solve many independent problems; ``solve_many(...)[i]`` matches ``solve(f1s[i], f2s[i])``.

    ``f1s``, ``f2s``: sequences of (Nᵢ, 3) bearing arrays (sizes may differ) or (B, N, 3)
    arrays; ``weights``: None or a sequence of (Nᵢ,) arrays; ``init``: None or a sequence of
    (R, t) or None per problem, the local solve's start (e.g. RANSAC poses to certify or
    improve) instead of the 8-point solution. ``workers`` threads run the
    compiled kernel (default 1). The batch is processed in chunks of ``chunk`` problems
    (``progress`` reports after each); ``executor`` (anything with ``map``, e.g. a
    ``concurrent.futures`` executor or a Dask ``Client.get_executor()``) runs the chunks
    there instead, each as one call of this function.
    """
    if not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    if executor is not None:
        if len(f1s) != len(f2s):
            raise ValueError(f"f1s has {len(f1s)} problems, f2s has {len(f2s)}")
        parts = [(f1s[i:i + chunk], f2s[i:i + chunk],
                  None if weights is None else weights[i:i + chunk], pure_rotation_threshold,
                  None if init is None else init[i:i + chunk])
                 for i in range(0, len(f1s), chunk)]
        return _merge(list(executor.map(_solve_part, parts)))
    A, B, W, offsets = _concat(f1s, f2s, weights)
    n = len(offsets) - 1
    starts = _starts(init, n)
    parts = []
    for lo in range(0, n, chunk):
        hi = min(lo + chunk, n)
        parts.append(_solve_range(A, B, W, offsets, lo, hi, workers, pure_rotation_threshold,
                                  starts))
        if progress:
            sys.stderr.write(f"\r  {hi}/{n} problems")
    if progress:
        sys.stderr.write("\n")
    return _merge(parts)


def _solve_part(args) -> BatchResult:
    f1s, f2s, ws, prt, init = args
    return solve_many(f1s, f2s, ws, pure_rotation_threshold=prt, chunk=len(f1s), init=init)


def _starts(init, n: int):
    """(R0s, t0s, has_init, per-problem init) from ``init`` (None or n entries)."""
    R0s, t0s, has = np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros(n, dtype=bool)
    if init is None:
        return R0s, t0s, has, [None] * n
    if len(init) != n:
        raise ValueError(f"init has {len(init)} entries for {n} problems")
    checked = []
    for i, pose in enumerate(init):
        if pose is not None:
            try:
                pose = check_init(pose)
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"init[{i}]: {exc}") from None
            R0s[i], t0s[i], has[i] = pose[0], pose[1], True
        checked.append(pose)
    return R0s, t0s, has, checked


def _solve_range(A, B, W, offsets, lo, hi, workers, prt, starts) -> BatchResult:
    t0 = time.perf_counter()
    r0, r1 = offsets[lo], offsets[hi]
    off = offsets[lo:hi + 1] - r0
    R0s, t0s, has, inits = starts
    out = fastpath.run(A[r0:r1], B[r0:r1], W[r0:r1], off, R0s[lo:hi], t0s[lo:hi], has[lo:hi],
                       threads=workers)
    fastpath.raise_for_bad_rows(out, ("f1s", "f2s"), first_problem=lo)
    escalated = {}
    for i in np.flatnonzero(~(out.col("OK") > 0)):
        a, b = off[i], off[i + 1]
        w = W[r0 + a:r0 + b]
        escalated[int(i)] = solve(A[r0 + a:r0 + b], B[r0 + a:r0 + b],  # normalises
                                  None if np.all(w == 1) else w, pure_rotation_threshold=prt,
                                  init=inits[lo + i])
    return BatchResult(out, escalated, prt, (time.perf_counter() - t0) / max(hi - lo, 1))


def _merge(parts: list[BatchResult]) -> BatchResult:
    if len(parts) == 1:
        return parts[0]
    out = fastpath.BatchOutput(*(np.concatenate([getattr(p._out, f) for p in parts])
                                 for f in ("R", "t", "lam", "spectrum", "s", "n_points")))
    escalated, base = {}, 0
    for p in parts:
        escalated.update({base + i: e for i, e in p._cache.items()})
        base += len(p)
    dt = float(np.mean([p._dt for p in parts]))
    return BatchResult(out, escalated, parts[0]._prt, dt)
