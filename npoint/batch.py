"""Many independent problems at once: ``solve_many`` (the compiled fast path, one call).

The bearings of all problems are concatenated and the compiled core (:mod:`npoint.core`:
unit rows, C of Eq. (9), 8-point start, damped Newton, the rigorous certificate, cheirality)
runs over the whole batch in one call, on ``workers`` threads with the GIL released.
Problems whose certificate does not close are finished one by one by :func:`npoint.solve`
(its escalation: a second start, the SDP), so the per-problem results are those of
``solve``. The result is a :class:`BatchResult`: arrays
for the whole batch at once, and an :class:`~npoint.estimate.Estimate` per problem built
when it is first accessed.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence

import numpy as np

from . import core
from .estimate import Estimate
from .problem import as_rows, as_weights
from .solver import PURE_ROTATION_THRESHOLD, check_init, estimate_from_core, solve
from .status import Route


class BatchResult(Sequence):
    """The results of :func:`solve_many`, in input order.

    Arrays over the batch: ``R`` (B, 3, 3), ``t`` (B, 3), ``cost`` (B,) (Eq. (7)),
    ``certified`` (B,) and ``path`` (list of :class:`npoint.Route`). ``result[i]`` is the
    :class:`Estimate` of problem i (what ``npoint.solve`` returns for it); it is built on first
    access and cached. A :class:`collections.abc.Sequence`: ``len``, iteration and slices work.

    Parameters
    ----------
    out : BatchOutput
        The core's output (:func:`npoint.core.run`).
    escalated : dict
        ``{i: Estimate}`` of the problems finished by :func:`npoint.solve`.
    pure_rotation_threshold : float
        Threshold of the pure-rotation statistic (§4.1).
    seconds_per_problem : float
        Stored as each estimate's ``timings["total"]``.
    """

    def __init__(self, out: core.BatchOutput, escalated: dict,
                 pure_rotation_threshold: float, seconds_per_problem: float):
        self._out, self._prt = out, pure_rotation_threshold
        self._cache: dict[int, Estimate] = dict(escalated)
        self._dt = seconds_per_problem
        self.R, self.t = out.R.copy(), out.t.copy()
        self.cost = out.col("cost").copy()
        self.certified = out.col("certified") > 0
        self.path = [Route.FAST_BATCH] * len(self.cost)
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
            self._cache[i] = estimate_from_core(
                self._out, i, core.certificate_dict(self._out, i), self._prt,
                {"total": self._dt, "batched": True}, Route.FAST_BATCH)
        return self._cache[i]

    def __repr__(self) -> str:
        return (f"BatchResult({len(self)} problems, {int(self.certified.sum())} certified, "
                f"{sum(p != Route.FAST_BATCH for p in self.path)} escalated)")

    def to_dict(self) -> dict:
        """Every problem's :meth:`Estimate.to_dict`, in order.

        Returns
        -------
        dict
            ``{"problems": [...]}``.
        """
        return {"problems": [self[i].to_dict() for i in range(len(self))]}

    def to_json(self, path=None) -> str:
        """The batch as JSON text, also written to ``path`` when given.

        Parameters
        ----------
        path : str or PathLike, optional
            File to write.

        Returns
        -------
        str
        """
        from .estimate import write_json

        return write_json(self.to_dict(), path)

    @classmethod
    def from_estimates(cls, estimates: Sequence[Estimate]) -> BatchResult:
        """A BatchResult holding the given estimates (e.g. read back from JSON).

        Parameters
        ----------
        estimates : sequence of Estimate
            One per problem.

        Returns
        -------
        BatchResult
        """
        self = cls.__new__(cls)
        self._out, self._prt, self._dt = None, PURE_ROTATION_THRESHOLD, float("nan")
        self._cache = dict(enumerate(estimates))
        self.R = np.array([e.R for e in estimates]).reshape(-1, 3, 3)
        self.t = np.array([e.t for e in estimates]).reshape(-1, 3)
        self.cost = np.array([e.cost for e in estimates], dtype=float)
        self.certified = np.array([e.certified for e in estimates], dtype=bool)
        self.path = [e.path for e in estimates]
        return self

    @classmethod
    def from_dict(cls, d: dict) -> BatchResult:
        """The inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            ``{"problems": [Estimate.to_dict(), ...]}``.

        Returns
        -------
        BatchResult
        """
        return cls.from_estimates([Estimate.from_dict(e) for e in d["problems"]])

    @classmethod
    def from_json(cls, path) -> BatchResult:
        """Read a batch written by :meth:`to_json`.

        Parameters
        ----------
        path : str or PathLike
            The file.

        Returns
        -------
        BatchResult
        """
        from .estimate import read_json

        return cls.from_dict(read_json(path))


def _concat(f1s, f2s, weights):
    """Concatenated bearings and weights with row offsets; shapes and types are checked here
    (errors name the problem), values by the core."""
    if len(f1s) != len(f2s):
        raise ValueError(f"f1s has {len(f1s)} problems, f2s has {len(f2s)}")
    if len(f1s) == 0:
        raise ValueError("no problems given")
    if isinstance(f1s, np.ndarray) and isinstance(f2s, np.ndarray) and f1s.ndim == 3:
        if f1s.shape != f2s.shape:
            raise ValueError(f"f1s and f2s have different shapes {f1s.shape}, {f2s.shape}")
        if f1s.shape[-1] != 3:
            raise ValueError(f"f1s must have shape (B, N, 3), got {f1s.shape}")
        A = as_rows(f1s.reshape(-1, 3), "f1s")
        B = as_rows(f2s.reshape(-1, 3), "f2s")
        sizes = np.full(len(f1s), f1s.shape[1], dtype=np.int64)
    else:
        A1, B1 = [], []
        for i, (a, b) in enumerate(zip(f1s, f2s, strict=True)):
            ok = (type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == 2
                  and a.shape[1] == 3)
            a = a if ok else as_rows(a, f"f1s[{i}]")
            ok = (type(b) is np.ndarray and b.dtype == np.float64 and b.ndim == 2
                  and b.shape[1] == 3)
            b = b if ok else as_rows(b, f"f2s[{i}]")
            if a.shape != b.shape:
                raise ValueError(f"problem {i}: f1 and f2 have different shapes "
                                 f"{a.shape}, {b.shape}")
            A1.append(a)
            B1.append(b)
        sizes = np.fromiter((len(a) for a in A1), dtype=np.int64, count=len(A1))
        A, B = np.concatenate(A1), np.concatenate(B1)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    W = None
    if weights is not None:
        if isinstance(weights, np.ndarray) and weights.ndim != 2:
            raise ValueError("weights must be a sequence of one (Nᵢ,) array per problem")
        if len(weights) != len(sizes):
            raise ValueError(f"weights has {len(weights)} entries for {len(sizes)} problems")
        parts = []
        for i, (wi, ni) in enumerate(zip(weights, sizes, strict=True)):
            try:
                parts.append(np.ones(ni) if wi is None else as_weights(wi, int(ni)))
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"weights[{i}]: {exc}") from None
        W = np.concatenate(parts)
    return A, B, W, offsets


def solve_many(
    f1s,
    f2s,
    *,
    weights=None,
    workers: int = 1,
    chunk: int = 5000,
    executor=None,
    progress: bool = False,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
    init=None,
) -> BatchResult:
    """Solve many independent problems; ``solve_many(...)[i]`` matches ``solve(f1s[i], f2s[i])``.

    All problems are concatenated and solved by one call of the compiled core per chunk (unit
    rows, C of Eq. (9), 8-point start, Newton, the rigorous certificate), on ``workers``
    threads with the GIL released; those whose certificate does not close are finished one by
    one by :func:`npoint.solve` (its escalation).

    Parameters
    ----------
    f1s, f2s : sequence of (Nᵢ, 3) arrays, or (B, N, 3) arrays
        The bearings of each problem (sizes may differ).
    weights : sequence of (Nᵢ,) arrays or None, optional
        Weights per problem (Eq. (13)); None entries mean unit weights.
    workers : int
        Threads running the compiled core (default 1).
    chunk : int
        Problems per core call (``progress`` reports after each; with ``executor``, the unit
        of work sent to it).
    executor : object with ``map``, optional
        E.g. a ``concurrent.futures`` executor or a Dask ``Client.get_executor()``: the chunks
        run there instead, each as one call of this function (docs/batch.md).
    progress : bool
        Report progress on stderr.
    pure_rotation_threshold : float
        Threshold of the pure-rotation statistic (§4.1).
    init : sequence of (R, t) or None, optional
        Per problem, the local solve's start (e.g. RANSAC poses to certify or improve) instead
        of the 8-point solution.

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError, TypeError
        Naming the problem and the row: ``f1s[2] row 4 contains NaN or inf``, mismatched
        lengths, fewer than 8 correspondences, bad ``workers``/``chunk``/``init``.

    Examples
    --------
    >>> import npoint
    >>> scenes = [npoint.make_scene(50 + 10 * k, 0.5, seed=k) for k in range(5)]
    >>> res = npoint.solve_many([s.f1 for s in scenes], [s.f2 for s in scenes], workers=2)
    >>> res
    BatchResult(5 problems, 5 certified, 0 escalated)
    >>> res.R.shape, bool(res.certified.all())
    ((5, 3, 3), True)
    >>> res[3].n_points
    80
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
    return solve_many(f1s, f2s, weights=ws, pure_rotation_threshold=prt, chunk=len(f1s),
                      init=init)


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
    out = core.run(A[r0:r1], B[r0:r1], None if W is None else W[r0:r1], off,
                   init=(R0s[lo:hi], t0s[lo:hi], has[lo:hi]), threads=workers)
    core.raise_for_input_errors(out, ("f1s", "f2s", "weights"), first_problem=lo)
    escalated = {}
    for i in np.flatnonzero(~(out.col("certified") > 0)):
        a, b = off[i], off[i + 1]
        w = None if W is None else W[r0 + a:r0 + b]
        escalated[int(i)] = solve(A[r0 + a:r0 + b], B[r0 + a:r0 + b], weights=w,
                                  pure_rotation_threshold=prt, init=inits[lo + i])
    return BatchResult(out, escalated, prt, (time.perf_counter() - t0) / max(hi - lo, 1))


def _merge(parts: list[BatchResult]) -> BatchResult:
    if len(parts) == 1:
        return parts[0]
    out = core.BatchOutput(*(np.concatenate([getattr(p._out, f) for p in parts])
                             for f in ("R", "t", "lam", "s", "n_points", "E")))
    escalated, base = {}, 0
    for p in parts:
        escalated.update({base + i: e for i, e in p._cache.items()})
        base += len(p)
    dt = float(np.mean([p._dt for p in parts]))
    return BatchResult(out, escalated, parts[0]._prt, dt)
