"""Python side of the compiled fast path: packing problems for :mod:`npoint.kernels` and
reading back poses, spectra and the error-bounded verdicts (the bounds of
:mod:`npoint.fastcert`, computed in the kernel) per problem.

:mod:`npoint.kernels` (numba) is imported on first use, so ``import npoint`` stays light; the
first call in a fresh environment compiles the kernels (~30 s per entry point, then cached on
disk next to the module; later processes load them in ~0.5 s).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from .local import LocalResult

_ENGINE: dict = {}
_PARALLEL = threading.Lock()


def _engine():
    if not _ENGINE:
        from . import kernels

        _ENGINE["k"] = kernels
        _ENGINE["consts"] = kernels.constants()
    return _ENGINE["k"], _ENGINE["consts"]


def warm_up() -> None:
    """Load (or compile) the kernels now rather than on the first solve."""
    rng = np.random.default_rng(0)
    f = rng.normal(size=(12, 3))
    f /= np.linalg.norm(f, axis=1, keepdims=True)
    run(f, f[::-1].copy(), np.ones(12), np.array([0, 12]))


@dataclass
class BatchOutput:
    """Raw kernel output for B problems (see :func:`npoint.kernels.solve_batch`)."""

    R: np.ndarray        # (B, 3, 3) cheirality-consistent rotations
    t: np.ndarray        # (B, 3)
    lam: np.ndarray      # (B, 23) multipliers of the adjugate relaxation (canonical frame)
    spectrum: np.ndarray  # (B, 15) eigenvalues of Q(λ), ascending (units of C / scale)
    s: np.ndarray        # (B, N_SCALARS) scalars, columns kernels.S_*
    n_points: np.ndarray  # (B,)

    def col(self, name: str) -> np.ndarray:
        k, _ = _engine()
        return self.s[:, getattr(k, "S_" + name)]


def run(f1: np.ndarray, f2: np.ndarray, w: np.ndarray, offsets: np.ndarray,
        R0: np.ndarray | None = None, t0: np.ndarray | None = None,
        has_init: np.ndarray | None = None, threads: int = 1) -> BatchOutput:
    """Run the compiled fast path on float64 bearings (rows ``offsets[b]:offsets[b+1]`` of
    ``f1``, ``f2`` and weights ``w`` form problem b; the kernel scales rows to unit norm and
    flags non-finite or zero rows, see :func:`raise_for_bad_rows`); ``threads > 1`` spreads
    the problems over that many of numba's threads."""
    k, consts = _engine()
    B = len(offsets) - 1
    if R0 is None:
        R0, t0, has_init = np.zeros((B, 3, 3)), np.zeros((B, 3)), np.zeros(B, dtype=bool)
    # one memory layout for every call: the kernels are compiled (and cached) for C order
    f1, f2, w, R0, t0 = (np.ascontiguousarray(a, dtype=float) for a in (f1, f2, w, R0, t0))
    has_init = np.ascontiguousarray(has_init, dtype=bool)
    if f1.ndim != 2 or f1.shape[1] != 3 or f2.shape != f1.shape or w.shape != (len(f1),):
        raise ValueError("run: f1, f2 must be (N, 3) and w (N,)")
    out = BatchOutput(np.empty((B, 3, 3)), np.empty((B, 3)), np.empty((B, 23)),
                      np.empty((B, 15)), np.empty((B, k.N_SCALARS)), np.diff(offsets))
    args = (f1, f2, w, offsets.astype(np.int64), R0, t0, has_init, *consts, k.GUESS_FRACTIONS,
            k.SEARCH_MAX_NEWTON, out.R, out.t, out.lam, out.spectrum, out.s)
    if threads > 1 and B > 1:
        import numba

        # numba's fallback threading layer (workqueue) must not be entered from two Python
        # threads at once; one batch at a time uses all the threads anyway
        with _PARALLEL:
            old = numba.get_num_threads()
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            try:
                k.solve_batch_parallel(*args)
            finally:
                numba.set_num_threads(old)
    else:
        k.solve_batch(*args)
    return out


SEARCH_NAMES = ("closed-form", "barrier", "not found")


def certificate_dict(out: BatchOutput, b: int) -> dict:
    """The ``Estimate.certificate`` dictionary of problem b (units of Eq. (7))."""
    k, _ = _engine()
    sc = out.s[b]
    scale = sc[k.S_SCALE]
    return {
        "certified": bool(sc[k.S_OK] > 0), "lower_bound": float(sc[k.S_LOWER] * scale),
        "cost": float(sc[k.S_COST] * scale), "gap_abs": float(sc[k.S_GAP] * scale),
        "gap_rel": float(sc[k.S_REL]), "min_eig": float(out.spectrum[b, 0] * scale),
        "error_bound": float(sc[k.S_ERR] * scale),
        "stationarity_residual": float(sc[k.S_RESID]), "formulation": "adjugate",
        "method": "float eigenvalues with backward-error bound",
        "multiplier_search": SEARCH_NAMES[int(sc[k.S_STATUS])],
        "search_newton_steps": int(sc[k.S_STEPS]),
    }


def refine(C: np.ndarray, R: np.ndarray, t: np.ndarray, *, max_iter: int = 100,
           grad_tol: float = 1e-15, max_retries: int = 40):
    """Compiled :func:`npoint.local.refine` (same algorithm and arguments; C scaled)."""
    k, _ = _engine()
    R1, t1, f, it, gn, conv, f0 = k.refine_C(
        np.ascontiguousarray(C, dtype=float), np.ascontiguousarray(R, dtype=float),
        np.asarray(t, dtype=float), max_iter, grad_tol, max_retries)
    return LocalResult(R1, t1, float(f), float(f0), int(it), float(gn), bool(conv))


def raise_for_bad_rows(out: BatchOutput, names: tuple[str, str] = ("f1", "f2"),
                       first_problem: int | None = None) -> None:
    """The ``ValueError`` of :func:`npoint.geometry.normalize_bearings` for the first problem
    whose bearings have a non-finite or zero row (the kernel reports it, it does not solve it).
    With ``first_problem`` the names get the problem's index, ``f1s[first_problem + b]``."""
    bad = np.flatnonzero(out.col("BAD") >= 0)
    if not len(bad):
        return
    b = int(bad[0])
    row, kind = int(out.col("BAD")[b]), int(out.col("BADKIND")[b])
    name = names[0] if kind <= 2 else names[1]
    if first_problem is not None:
        name = f"{name}[{first_problem + b}]"
    what = "contains NaN or inf" if kind in (1, 3) else "is a zero vector"
    raise ValueError(f"{name} row {row} {what}")


def gnc_step(MM: np.ndarray, M: np.ndarray, w: np.ndarray, R: np.ndarray, t: np.ndarray,
             max_iter: int, max_retries: int = 6):
    """Compiled inner round of :func:`npoint.robust.solve_robust` (:func:`kernels.gnc_step`)."""
    k, _ = _engine()
    return k.gnc_step(MM, M, w, R, t, max_iter, max_retries)
