"""Python face of the compiled core ``npoint._core`` (C++17, ``src/npoint_core/``).

The core runs the common route of :func:`npoint.solve` — unit rows, C of Eq. (9)/(13), the
8-point start, damped Newton on SO(3) × S², the multipliers of the ``adjugate`` relaxation,
cheirality, and the rigorous verdict (docs/notes/rigour.md) — for one problem or a batch on
threads, with the GIL released. This module packs inputs, holds the settings (one place:
:class:`CoreOptions`), builds the formulation constants the core needs once, and turns the
core's per-problem scalars into errors, certificates and :class:`~npoint.estimate.Estimate`
fields.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from .errors import CoreUnavailableError
from .estimate import FAST_FIELDS, Estimate, PendingCertificate
from .problem import F64, as_real_array
from .status import Reason

try:
    from . import _core
except ImportError as exc:  # a broken or partial install: say what to do, in one line
    raise CoreUnavailableError(
        f"npoint's compiled core (npoint._core) cannot be loaded ({exc}); reinstall npoint "
        "(`pip install .` builds it; it needs a C++17 compiler)") from exc

SCALARS: tuple[str, ...] = tuple(_core.SCALARS)
"""Names of the per-problem scalars the core returns (columns of ``BatchOutput.s``), in
the core's order (``npoint._core.SCALARS``, src/npoint_core/pipeline.hpp).
"""
COL: dict[str, int] = {name: i for i, name in enumerate(SCALARS)}
"""The column of each of :data:`SCALARS` (in ``BatchOutput.s`` and :func:`run_one`'s scalars)."""
TOL_ABS_MAX_REL: float = float(_core.TOL_ABS_MAX_REL)
"""tol_abs (given or automatic) is at most TOL_ABS_MAX_REL·U, or U for an exact fit: a larger
absolute tolerance would certify poses far from the optimum (docs/notes/rigour.md §5)."""
WEIGHT_RANGE: tuple[float, float] = (float(_core.MIN_WEIGHT), float(_core.MAX_WEIGHT))
"""Positive weights must lie in this range (beyond it C or the certificate's rounding bounds
under- or overflow; only the ratios of the weights matter)."""
EXACT_FIT_RESIDUAL: float = float(_core.EXACT_FIT_RESIDUAL)
"""A pose at which every positively weighted residual |f1ᵢᵀEf2ᵢ| is at most this fits the data
exactly up to rounding; the minimum being ≥ 0, its cost U bounds its gap."""


def residual_max(f1: np.ndarray, f2: np.ndarray, w: np.ndarray | None, R: np.ndarray,
                 t: np.ndarray) -> float:
    """max |f1ᵢᵀ [t]×R f2ᵢ| over the rows with positive weight (unit bearings).

    Parameters
    ----------
    f1, f2 : (N, 3) ndarray
        Unit bearings.
    w : (N,) ndarray or None
        Weights.
    R : (3, 3) ndarray
        Rotation.
    t : (3,) ndarray
        Translation.

    Returns
    -------
    float
    """
    E = np.cross(np.eye(3), np.asarray(t, float)) @ np.asarray(R, float)  # [t]× R
    r = np.abs(_core.residuals(_float64_rows(f1), _float64_rows(f2), np.ascontiguousarray(E)))
    if w is not None:
        r = r[np.asarray(w) > 0]
    return float(r.max()) if len(r) else 0.0


def tol_abs_bound(upper: float, max_residual: float) -> float:
    """The largest tol_abs a verdict uses: ``TOL_ABS_MAX_REL · U``, or U itself when every
    residual is at most :data:`EXACT_FIT_RESIDUAL` (an exact fit; the minimum is ≥ 0).

    Parameters
    ----------
    upper : float
        The certified upper bound U of the cost (Eq. (7) units).
    max_residual : float
        :func:`residual_max` at the pose.

    Returns
    -------
    float
    """
    if max_residual <= EXACT_FIT_RESIDUAL:
        return float(upper)
    return TOL_ABS_MAX_REL * float(upper)

SEARCH_NAMES = ("closed-form", "barrier", "not found")
"""How the multipliers of a certificate were found (``certificate["multiplier_search"]``):
the closed-form guess, the barrier search, or neither (docs/notes/speed.md).
"""
REASONS = tuple(Reason)  # in the order of the core's codes (src/npoint_core/verdict.hpp)
""":class:`npoint.Reason` in the order of the core's reason codes
(src/npoint_core/verdict.hpp).
"""
REASON_TEXT = {
    Reason.CERTIFIED: "the gap is within the tolerance",
    Reason.GAP: "the proved lower bound is further below the cost than the tolerance allows",
    Reason.PRECISION: "the rounding-error bound of double precision for this data alone "
                      "exceeds the tolerance (e.g. weights spanning many decades)",
    Reason.NOT_ROTATION: "the pose is not a rotation",
    Reason.NO_BOUND: "no shift made Q(λ) provably positive definite",
}
"""A sentence per :class:`npoint.Reason` (``certificate["reason_text"]``)."""
_REASON_AND_TEXT = tuple((r, REASON_TEXT[r]) for r in REASONS)  # by code: no Enum hashing
CERTIFICATE_METHOD = ("IEEE-754 bounds: Rump's Cholesky test of Q(λ) + σI, the rounding of C "
                      "and Q bounded a priori, cost bounded at an exactly feasible point")
"""How the fast certificate is proved, in words (``certificate["method"]``); the
derivation of every bound is docs/notes/rigour.md.
"""
STARTS = {"eight-point": 0, "given": 1, "second-eigenvector": 2}
"""The core's codes for the start of the local solve: the 8-point solution (the
eigenvector of the smallest eigenvalue of C, projected onto the essential manifold), the
caller's pose, or the second eigenvector of C (the escalation's second start)."""


def check_tolerances(tol_rel, tol_abs) -> None:
    """Check a certificate tolerance pair (the one check every entry point uses).

    Parameters
    ----------
    tol_rel : float
        Relative tolerance, ``0 ≤ tol_rel < 1``.
    tol_abs : float or None
        Absolute tolerance, finite ≥ 0, or None (automatic).

    Raises
    ------
    TypeError
        A value that is not a number (booleans included).
    ValueError
        A value out of range.
    """
    if type(tol_rel) is float and 0.0 <= tol_rel < 1.0 and tol_abs is None:
        return
    if isinstance(tol_rel, bool) or not isinstance(tol_rel, (int, float, np.floating)):
        raise TypeError(f"tol_rel must be a number, got {type(tol_rel).__name__}")
    if not (np.isfinite(tol_rel) and 0 <= tol_rel < 1):
        raise ValueError(f"tol_rel must be in [0, 1), got {tol_rel!r}")
    if tol_abs is not None:
        if isinstance(tol_abs, bool) or not isinstance(tol_abs, (int, float, np.floating)):
            raise TypeError(f"tol_abs must be a number or None, got {type(tol_abs).__name__}")
        if not (np.isfinite(tol_abs) and tol_abs >= 0):
            raise ValueError(f"tol_abs must be a finite number >= 0 or None, got {tol_abs!r}")


@dataclass(frozen=True)
class CoreOptions:
    """Every setting of the compiled route, defined once (passed to the core per call).

    ``tol_rel``, ``tol_abs``: a pose is certified when the proved gap is at most
    ``tol_rel · U + tol_abs`` (U the certified upper bound of the cost, in the units of
    Eq. (7)). ``tol_abs=None`` (default) is automatic: twice the *precision floor* of the
    certificate (the part of the gap that rounding alone forces: the certificate is then
    "optimal to within double precision for this data"), but never more than
    ``1e-12 · Σᵢ min(wᵢ, w_med)`` (w_med the median positive weight; ``1e-12 · N`` without
    weights), so that a few very large weights cannot make it vacuous. Any tol_abs, given or
    automatic, is then lowered to at most ``1e-3 · U`` (:func:`tol_abs_bound`): an absolute
    slack above a thousandth of the cost would certify poses far from the optimum (rows
    repeated or weighted to dominate tr C carry all the rounding and none of the cost) —
    unless every residual is at most 1e-10 (an exact fit, where U itself bounds the gap;
    docs/notes/rigour.md §5).

    Raises
    ------
    ValueError
        On construction, for a negative or non-integer count or a bad tolerance.

    Examples
    --------
    >>> import npoint
    >>> opts = npoint.CoreOptions(max_iter=50)
    >>> sc = npoint.make_scene(60, 0.5, seed=1)
    >>> npoint.solve(sc.f1, sc.f2, options=opts).certified
    True
    """

    max_iter: int = 100
    """Newton iterations (damped Newton on SO(3) × S²)."""
    grad_tol: float = 1e-15
    """Riemannian gradient norm of eᵀ(C / 2^⌊log₂ tr C⌋)e at which Newton stops."""
    max_retries: int = 40
    """Damping increases per Newton iteration."""
    guess_fractions: tuple[float, ...] = (0.5, 0.25, 0.75, 0.1, 0.9, 0.05)
    """Fractions f of the e-block margin tried by the closed-form multiplier guess."""
    max_newton: int = 80
    """Newton steps of the barrier multiplier search (~7 when it succeeds)."""
    tol_rel: float = 1e-6
    """Relative tolerance of the certificate (the default of :func:`npoint.solve`)."""
    tol_abs: float | None = None
    """Absolute tolerance, or None for the automatic one (see the class docstring)."""

    def __post_init__(self):
        for name in ("max_iter", "max_retries", "max_newton"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
                raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
        check_tolerances(self.tol_rel, self.tol_abs)
        if not (np.isfinite(self.grad_tol) and self.grad_tol >= 0):
            raise ValueError(f"grad_tol must be a finite number >= 0, got {self.grad_tol!r}")

    def __getstate__(self) -> dict:
        # the cached core settings are a native object: rebuilt on first use, never pickled
        return {k: v for k, v in self.__dict__.items() if k != "settings"}

    @functools.cached_property
    def settings(self) -> _core.Settings:
        """The settings as the core takes them (converted once per options, not per call)."""
        return _core.make_settings(
            int(self.max_iter), float(self.grad_tol), int(self.max_retries),
            [float(v) for v in self.guess_fractions], int(self.max_newton),
            float(self.tol_rel), -1.0 if self.tol_abs is None else float(self.tol_abs))

    def with_tolerances(self, tol_rel: float, tol_abs: float | None) -> CoreOptions:
        """These options with the certificate tolerances replaced (``self`` if unchanged).

        Parameters
        ----------
        tol_rel : float
            Relative tolerance.
        tol_abs : float or None
            Absolute tolerance (None: automatic).

        Returns
        -------
        CoreOptions
        """
        if tol_rel == self.tol_rel and tol_abs == self.tol_abs:
            return self
        return dataclasses.replace(self, tol_rel=float(tol_rel),
                                   tol_abs=None if tol_abs is None else float(tol_abs))


DEFAULT = CoreOptions()
"""The default :class:`CoreOptions`."""


@functools.lru_cache(maxsize=1)
def engine():
    """The core's engine with the canonical-frame constants of the ``adjugate`` relaxation
    (src/npoint_core/adjugate.hpp), computed once from :mod:`npoint.formulations` and cached.

    Returns
    -------
    npoint._core.Engine
    """
    from . import formulations

    form = formulations.get("adjugate")
    A = form.A
    x = np.concatenate([np.diag([1.0, 1.0, 0.0]).ravel(), [0, 0, 1.0], [0, 0, 1.0]])
    G = (A @ x).T
    U, S, Vt = np.linalg.svd(G)
    r = int(np.count_nonzero(S > 1e-10 * S[0]))
    P = Vt[:r].T @ np.diag(1.0 / S[:r]) @ U[:, :r].T
    N = Vt[r:].T
    We, Wa = _complement(x[:9]), _complement(x[9:])
    Me = We.T @ np.tensordot(N.T, A[:, :9, :9], axes=1) @ We  # Σₖ Nₖₗ Wᵀ Aₖ W per l
    Ma = Wa.T @ np.tensordot(N.T, A[:, 9:, 9:], axes=1) @ Wa
    # directions of the family that act only on the null vectors project to 0: drop them
    Svec = np.column_stack([Me.reshape(len(Me), -1), Ma.reshape(len(Ma), -1)])
    _, sv, Zt = np.linalg.svd(Svec.T, full_matrices=False)
    Z = Zt[sv > 1e-12 * sv[0]].T
    Me = np.ascontiguousarray(np.tensordot(Z.T, Me, axes=1))
    Ma = np.ascontiguousarray(np.tensordot(Z.T, Ma, axes=1))
    Ap = np.linalg.pinv(Ma.reshape(len(Ma), 25).T)
    Apinv = np.linalg.pinv(form.A_flat.T)
    c = np.ascontiguousarray
    eng = _core.make_engine(c(P[:, :9]), c(N @ Z), We, Wa, Me, Ma, c(Ap), c(Apinv),
                            c(A), c(form.b.astype(float)), float(form.feasible_norm2))
    eng.set_result(Estimate, PendingCertificate, time.perf_counter, list(FAST_FIELDS))
    return eng


def _complement(v: np.ndarray) -> np.ndarray:
    n = len(v)
    Q, _ = np.linalg.qr(np.column_stack([v, np.eye(n)]))
    return np.ascontiguousarray(Q[:, 1:n])


@dataclass
class BatchOutput:
    """Raw core output for B problems: poses, multipliers and the scalars :data:`SCALARS`.

    Attributes
    ----------
    R : (B, 3, 3) ndarray
        Cheirality-consistent rotations.
    t : (B, 3) ndarray
        Unit translations.
    lam : (B, 23) ndarray
        Multipliers of the ``adjugate`` certificate, original frame, in units of C / 2^scale_exp.
    s : (B, len(SCALARS)) ndarray
        The per-problem scalars (cost, bounds, verdict, error codes, …).
    n_points : (B,) ndarray
        Correspondences per problem.
    E : (B, 3, 3) ndarray
        ``[t]× R`` of each problem (Eq. (2)).
    """

    R: np.ndarray        # (B, 3, 3) cheirality-consistent rotations
    t: np.ndarray        # (B, 3)
    lam: np.ndarray      # (B, 23) multipliers, original frame, units of C / 2^scale_exp
    s: np.ndarray        # (B, len(SCALARS))
    n_points: np.ndarray  # (B,)
    E: np.ndarray        # (B, 3, 3)

    def col(self, name: str) -> np.ndarray:
        """The column ``name`` of :data:`SCALARS` over the batch.

        Parameters
        ----------
        name : str
            One of :data:`SCALARS`.

        Returns
        -------
        (B,) ndarray
        """
        return self.s[:, COL[name]]

    def get(self, b: int, name: str) -> float:
        """The scalar ``name`` of problem ``b`` as a float.

        Parameters
        ----------
        b : int
            The problem.
        name : str
            One of :data:`SCALARS`.

        Returns
        -------
        float
        """
        return float(self.s[b, COL[name]])


def run(f1: np.ndarray, f2: np.ndarray, w: np.ndarray | None, offsets: np.ndarray, *,
        init: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        options: CoreOptions = DEFAULT, certify: bool = True, start: str = "eight-point",
        threads: int = 1) -> BatchOutput:
    """Solve problems b = 0…B−1 (rows ``offsets[b]:offsets[b+1]`` of ``f1``, ``f2``, ``w``).

    The whole common route in C++: unit rows, C of Eq. (9)/(13), the start, damped Newton on
    SO(3) × S², cheirality, the multipliers and the rigorous verdict, on ``threads`` threads with
    the GIL released.

    Parameters
    ----------
    f1, f2 : (M, 3) float arrays
        The concatenated bearings of all problems.
    w : (M,) float array or None
        Their weights.
    offsets : (B + 1,) int array
        Row offsets of the problems.
    init : (R0 (B, 3, 3), t0 (B, 3), has_init (B,)), optional
        Start problem b from (R0[b], t0[b]) where ``has_init[b]``.
    options : CoreOptions
        Settings (Newton, multiplier search, tolerances).
    certify : bool
        Compute the certificates.
    start : {"eight-point", "given", "second-eigenvector"}
        The start of the problems without ``init``.
    threads : int
        Worker threads.

    Returns
    -------
    BatchOutput
        Rows are validated and normalised by the core; :func:`raise_for_input_errors` turns what
        it flags into errors.
    """
    c = np.ascontiguousarray
    f1, f2 = c(f1, dtype=np.float64), c(f2, dtype=np.float64)
    offsets = c(offsets, dtype=np.int64)
    if w is not None:
        w = c(w, dtype=np.float64)
    R0 = t0 = has = None
    if init is not None:
        R0, t0, has = c(init[0], dtype=np.float64), c(init[1], dtype=np.float64), c(
            init[2], dtype=bool)
    R, t, lam, s, E = engine().solve(f1, f2, w, offsets, R0, t0, has, options.settings,
                                     bool(certify), STARTS[start], int(threads))
    return BatchOutput(R, t, lam, s, offsets[1:] - offsets[:-1], E)


def _float64_rows(a: np.ndarray) -> np.ndarray:
    if a.dtype is F64 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.float64)


def run_one(f1: np.ndarray, f2: np.ndarray, w: np.ndarray | None,
            init: tuple[np.ndarray, np.ndarray] | None = None, options: CoreOptions = DEFAULT,
            certify: bool = True, start: str = "eight-point"
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]]:
    """One problem through the core: the lean path of :func:`npoint.solve` (no batch arrays).

    Parameters
    ----------
    f1, f2 : (N, 3) float arrays
        Bearings (validated and normalised by the core).
    w : (N,) float array or None
        Weights.
    init : (R0 (3, 3), t0 (3,)), optional
        Start pose (then ``start`` is ignored).
    options : CoreOptions
        Settings.
    certify : bool
        Compute the certificate.
    start : {"eight-point", "given", "second-eigenvector"}
        The start without ``init``.

    Returns
    -------
    (R, t, E, lam, s)
        The cheirality-consistent pose, ``E = [t]× R``, the multipliers (a (23,) array) in the
        units of Eq. (7) (original frame) and the scalars :data:`SCALARS` (a tuple indexed
        like a row of ``BatchOutput.s``; ``s[0]`` is the input-error code,
        :func:`raise_for_error`).
    """
    R0, t0 = start_arrays(init)
    # the binding converts other float dtypes and layouts to C-contiguous float64 itself
    return engine().solve1(f1, f2, w, R0, t0, options.settings, certify, STARTS[start])


def start_arrays(init: tuple[np.ndarray, np.ndarray] | None
                 ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A start pose as the core's bindings take it.

    Parameters
    ----------
    init : (R0, t0) or None
        The start pose (its shapes are checked by the bindings).

    Returns
    -------
    (R0, t0)
        C-contiguous float64 arrays, or ``(None, None)`` without ``init``.

    Raises
    ------
    TypeError
        When R0 or t0 is not a real numeric array.
    """
    if init is None:
        return None, None
    R0, t0 = (np.ascontiguousarray(as_real_array(v, name))
              for v, name in zip(init, ("init R", "init t"), strict=True))
    return R0, t0


_INPUT_ERRORS = {
    1: ("f1", "row", "contains NaN or inf"), 2: ("f1", "row", "is a zero vector"),
    3: ("f2", "row", "contains NaN or inf"), 4: ("f2", "row", "is a zero vector"),
    5: ("weights", "entry", "is NaN or inf"), 6: ("weights", "entry", "is negative"),
    8: ("weights", "entry", "is outside [1e-100, 1e100] (0 is allowed; rescale the weights: "
        "only their ratios matter)"),
}


def input_error(code: int, row: int, names: tuple[str, str, str] = ("f1", "f2", "weights"),
                problem: int | None = None) -> str:
    """The message for an input the core flagged.

    Parameters
    ----------
    code : int
        The error code of ``_core.validate`` or of a solve's ``error`` scalar (1–6 and 8: a bad
        row or weight, 7: fewer than 8 correspondences with positive weight).
    row : int
        The row (for code 7: the number of usable correspondences).
    names : (str, str, str)
        How to call f1, f2 and the weights in the message.
    problem : int, optional
        The problem of a batch, named in the message.

    Returns
    -------
    str
    """
    from .problem import MIN_POINTS

    if code == 7:
        where = "" if problem is None else f"problem {problem}: "
        return (f"{where}need at least {MIN_POINTS} correspondences with positive weight, "
                f"got {row}")
    key, kind, what = _INPUT_ERRORS[code]
    name = dict(zip(("f1", "f2", "weights"), names, strict=True))[key]
    if problem is not None:
        name = f"{name}[{problem}]"
    return f"{name} {kind} {row} {what}"


def raise_for_input_errors(out: BatchOutput, names: tuple[str, str, str] = ("f1", "f2", "weights"),
                           first_problem: int | None = None) -> None:
    """Raise the ``ValueError`` for the first problem whose input the core flagged.

    A non-finite or zero bearing row, a bad weight, or fewer than 8 correspondences with
    positive weight.

    Parameters
    ----------
    out : BatchOutput
        The core's output.
    names : (str, str, str)
        How to call f1, f2 and the weights.
    first_problem : int, optional
        Index of problem 0 of ``out`` in the caller's batch: the names then carry the problem's
        index (``f1s[k]``).

    Raises
    ------
    ValueError
        Naming the problem, the array, the row and what is wrong.
    """
    err = out.col("error")
    if err.any():
        bad = np.flatnonzero(err != 0)
        b = int(bad[0])
        raise ValueError(input_error(int(err[b]), int(out.get(b, "error_row")), names,
                                     None if first_problem is None else first_problem + b))


def raise_for_error(s: tuple[float, ...]) -> None:
    """The ``ValueError`` for a problem whose input the core flagged (scalars of
    :func:`run_one`), if any.

    Parameters
    ----------
    s : tuple of float
        The problem's scalars.

    Raises
    ------
    ValueError
        Naming the array, the row and what is wrong.
    """
    if s[_ERROR]:
        raise ValueError(input_error(int(s[_ERROR]), int(s[COL["error_row"]])))


def scale(out: BatchOutput, b: int) -> float:
    """2^scale_exp of problem b: the core works with C / 2^⌊log₂ tr C⌋ (an exact scaling).

    Parameters
    ----------
    out : BatchOutput
        The core's output.
    b : int
        The problem.

    Returns
    -------
    float
    """
    return float(np.ldexp(1.0, int(out.get(b, "scale_exp"))))


def certificate_dict(out: BatchOutput, b: int) -> dict:
    """The ``Estimate.certificate`` of problem b of a batch (:func:`certificate_from`).

    Parameters
    ----------
    out : BatchOutput
        The core's output.
    b : int
        The problem.

    Returns
    -------
    dict
    """
    lam = (out.lam[b] * scale(out, b)).tolist()
    return certificate_from(out.s[b].tolist(), lam)


(_ERROR, _SCALE_EXP, _CERTIFIED, _REASON, _LOWER, _UPPER, _COST, _GAP, _GAP_REL, _TOL_ABS,
 _TOL_REL, _ALLOWED, _FLOOR, _DELTA, _MIN_EIG, _STATIONARITY, _EPS_C, _EPS_Q, _RUMP_C, _SIGMA,
 _MANIFOLD, _SEARCH, _SEARCH_STEPS) = (COL[k] for k in (
    "error", "scale_exp", "certified", "reason", "lower", "upper", "cost", "gap", "gap_rel",
    "tol_abs", "tol_rel", "allowed", "floor", "delta", "min_eig", "stationarity", "eps_C",
    "eps_Q", "rump_c", "sigma", "manifold", "search", "search_steps"))


def certificate_from(s, lam: list[float]) -> dict:
    """The ``Estimate.certificate`` of one problem, in the units of Eq. (7).

    It carries what :func:`npoint.verify.certify` needs to re-prove it in exact arithmetic
    without re-solving: λ in the original frame (``lam``) and the proved shift ``delta``.

    Parameters
    ----------
    s : sequence of float
        The problem's scalars :data:`SCALARS` (a row of ``BatchOutput.s``, or those of
        :func:`run_one`).
    lam : list of float
        Its multipliers in the units of Eq. (7) (× 2^scale_exp).

    Returns
    -------
    dict
        ``certified``, ``reason`` (:class:`npoint.Reason`), ``reason_text``, ``lower_bound``,
        ``upper_bound``, ``cost``, ``gap_abs``, ``gap_rel``, ``tol_rel``, ``tol_abs``,
        ``allowed_gap``, ``precision_floor``, ``formulation``, ``method``, ``lam``, ``delta``,
        ``min_eig``, ``stationarity_residual``, ``error_terms``, ``multiplier_search``,
        ``search_newton_steps``.

    References
    ----------
    Lagrangian duality for Eq. (14): Q(λ) = C₀ − Σλᵢ Aᵢ ⪰ −δI proves f* ≥ bᵀλ − δ‖x‖²
    (J. Zhao, TPAMI 2020, Eq. (19)); the rounding-error bounds are docs/notes/rigour.md.
    """
    sc = math.ldexp(1.0, int(s[_SCALE_EXP]))
    reason, text = _REASON_AND_TEXT[int(s[_REASON])]
    return {
        "certified": s[_CERTIFIED] > 0, "reason": reason, "reason_text": text,
        "lower_bound": s[_LOWER], "upper_bound": s[_UPPER], "cost": s[_COST],
        "gap_abs": s[_GAP], "gap_rel": s[_GAP_REL], "tol_rel": s[_TOL_REL],
        "tol_abs": s[_TOL_ABS], "allowed_gap": s[_ALLOWED], "precision_floor": s[_FLOOR],
        "formulation": "adjugate", "method": CERTIFICATE_METHOD,
        "lam": lam, "delta": s[_DELTA] * sc,
        "min_eig": s[_MIN_EIG] * sc, "stationarity_residual": s[_STATIONARITY],
        "error_terms": {"eps_C": s[_EPS_C] * sc, "eps_Q": s[_EPS_Q] * sc,
                        "rump_c": s[_RUMP_C] * sc, "sigma": s[_SIGMA] * sc,
                        "manifold": s[_MANIFOLD]},
        "multiplier_search": SEARCH_NAMES[int(s[_SEARCH])],
        "search_newton_steps": int(s[_SEARCH_STEPS]),
    }


@dataclass(frozen=True)
class LocalResult:
    """Result of :func:`refine` (costs in the units of the C given).

    Attributes
    ----------
    R, t : ndarray
        The refined pose.
    cost, initial_cost : float
        eᵀCe at the end and at the start, to the rounding of Newton's factor of C (~1e-16·tr C
        absolute).
    iterations : int
        Newton iterations.
    gradient_norm : float
        Riemannian gradient norm at the end.
    converged : bool
        Whether ``grad_tol`` was reached.
    """

    R: np.ndarray
    t: np.ndarray
    cost: float
    initial_cost: float
    iterations: int
    gradient_norm: float
    converged: bool


def refine(C: np.ndarray, R: np.ndarray, t: np.ndarray,
           options: CoreOptions = DEFAULT) -> LocalResult:
    """Damped Newton on SO(3) × S² for eᵀCe from (R, t) (src/npoint_core/newton.hpp).

    Parameters
    ----------
    C : (9, 9) ndarray
        The data matrix of Eq. (9); it should be scaled (trace ≈ 1) for ``grad_tol`` to be
        meaningful.
    R : (3, 3) ndarray
        Start rotation.
    t : (3,) ndarray
        Start translation.
    options : CoreOptions
        ``max_iter``, ``grad_tol``, ``max_retries``.

    Returns
    -------
    LocalResult
        Never a higher cost than at the start.
    """
    c = np.ascontiguousarray
    R1, t1, f, f0, it, gn, conv = _core.refine(
        c(C, dtype=np.float64), c(R, dtype=np.float64), c(np.asarray(t).ravel(),
                                                           dtype=np.float64),
        int(options.max_iter), float(options.grad_tol), int(options.max_retries))
    return LocalResult(R1, t1, float(f), float(f0), int(it), float(gn), bool(conv))


def unit_rows(f: np.ndarray, name: str = "f") -> np.ndarray:
    """Rows of a float64 (N, 3) array scaled to unit norm by the core (the package's one
    normalisation).

    Parameters
    ----------
    f : (N, 3) ndarray
        The rows.
    name : str
        How to call the array in an error.

    Returns
    -------
    (N, 3) ndarray

    Raises
    ------
    ValueError
        Naming the first non-finite or zero row.
    """
    out, row, kind = _core.unit_rows(np.ascontiguousarray(f, dtype=np.float64))
    if row >= 0:
        what = "contains NaN or inf" if kind == 1 else "is a zero vector"
        raise ValueError(f"{name} row {row} {what}")
    return out


def data_matrix(f1: np.ndarray, f2: np.ndarray, w: np.ndarray | None = None
                ) -> tuple[np.ndarray, float, float]:
    """C of Eq. (9)/(13) for unit bearings, with a bound on its rounding error.

    Parameters
    ----------
    f1, f2 : (N, 3) ndarray
        Unit bearings.
    w : (N,) ndarray, optional
        Weights.

    Returns
    -------
    (C, Σw, bound on ‖Ĉ − C‖₂) : (ndarray, float, float)
        The computed C (pairwise summation), the sum of the weights and a rigorous bound on its
        rounding error (docs/notes/rigour.md §2).
    """
    c = np.ascontiguousarray
    return _core.data_matrix(c(f1, dtype=np.float64), c(f2, dtype=np.float64),
                             None if w is None else c(w, dtype=np.float64))
