"""Relative pose: the certified fast path (default) and Algorithm 1 (``method="sdp"``).

The fast path runs the compiled core (:mod:`npoint.core`): 8-point start (or the caller's
pose), damped Newton on SO(3) × S², the multipliers of the ``adjugate`` relaxation and the
rigorous verdict (docs/notes/rigour.md). Only when that does not certify does it escalate:
a second local start, then the SDP of ``formulation`` (default ``adjugate``) polished and
certified by the core; failing both it returns the best pose found, marked not certified.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from . import core, formulations
from .errors import SolverError
from .estimate import FAST_FIELDS, Estimate, RankTest
from .geometry import check_rotation, decompose, skew
from .problem import Problem, as_pair
from .status import Route

RANK_THRESHOLD = 1e-5
"""Default threshold on σ₂/σ₁ of X_e and X_t for the rank diagnostic of Theorem 2.

The paper uses 1e-6 on σ₂ (with σ₁ ≈ 2) for SDPA; with clarabel at the tolerances of
:mod:`npoint.sdp.clarabel_backend` noise-free instances give σ₂/σ₁ up to ~5e-6. The test is
a diagnostic only: it passes on scenes where (11) is not tight (docs/notes/sdp-accuracy.md)."""

PURE_ROTATION_THRESHOLD = 5e-3
"""Default threshold on the pure-rotation statistic (mean sine of the parallax, §7.2.3).

At 0.5 px noise and 800 px focal length the statistic of a pure rotation is ~1e-3; a
translation of 2 with points at depth 4–8 gives ~0.2."""

TOL_REL = core.DEFAULT.tol_rel
"""Default relative tolerance of a certificate: gap ≤ 1e-6 · (certified cost) + tol_abs."""


METHODS = ("fast", "sdp")
"""The values of ``solve(method=…)``: ``"fast"`` (the certified fast path, default) and
``"sdp"`` (Algorithm 1 of the paper).
"""


def _core_options(options, tol_rel, tol_abs) -> core.CoreOptions:
    """``options`` (default :data:`npoint.core.DEFAULT`) with the certificate tolerances."""
    core.check_tolerances(tol_rel, tol_abs)
    base = options if options is not None else core.DEFAULT
    if not isinstance(base, core.CoreOptions):
        raise TypeError("options must be a npoint.core.CoreOptions")
    return base.with_tolerances(tol_rel, tol_abs)


def _check_options(polish, rank_threshold, pure_rotation_threshold, method, certify):
    if polish is not True and polish is not False:
        raise TypeError("polish must be True or False")
    if certify is not None and certify is not True and certify is not False:
        raise TypeError("certify must be True, False or None")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    for name, v in (("rank_threshold", rank_threshold),
                    ("pure_rotation_threshold", pure_rotation_threshold)):
        if (isinstance(v, bool) or not isinstance(v, (int, float, np.floating))
                or not (math.isfinite(v) and v > 0)):
            raise ValueError(f"{name} must be a positive number, got {v!r}")


def solve(
    f1,
    f2,
    *,
    weights=None,
    method: str = "fast",
    formulation: str | None = None,
    backend: str = "clarabel",
    polish: bool = True,
    certify: bool | None = None,
    init: tuple[np.ndarray, np.ndarray] | None = None,
    tol_rel: float = TOL_REL,
    tol_abs: float | None = None,
    rank_threshold: float = RANK_THRESHOLD,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
    solver_options: dict | None = None,
    options: core.CoreOptions | None = None,
) -> Estimate:
    """Certifiably optimal relative pose from N ≥ 8 bearing correspondences.

    Minimises the algebraic error of Eq. (7), ``Σᵢ wᵢ (f1ᵢᵀ E f2ᵢ)²`` over essential matrices
    ``E = [t]× R``, and proves the result optimal when it can.

    Parameters
    ----------
    f1, f2 : (N, 3) real arrays
        Bearing vectors with ``f1ᵢᵀ E f2ᵢ = 0`` (Eq. (6)); rows are scaled to unit norm.
    weights : (N,) array, optional
        Non-negative weights of the weighted problem, Eq. (13).
    method : {"fast", "sdp"}
        ``"fast"`` (default): local solve + rigorous certificate, escalating when needed;
        ``"sdp"``: Algorithm 1, the relaxation (18) of ``formulation`` rounded by Eq. (20).
    formulation : str, optional
        The QCQP whose SDP relaxation is solved — by ``method="sdp"`` (default ``"zhao"``,
        Eq. (11)) or by the fast path's escalation (default ``"adjugate"``): ``"zhao"``,
        ``"ert"`` (10), ``"eg"`` (37), ``"right"``, ``"both"``, ``"adjugate"``. Certificates
        always use the ``adjugate`` relaxation (the tightest); for another, use
        :func:`npoint.verify.certify`.
    backend : {"clarabel", "cvxpy", "sdpa"}
        SDP solver, wherever an SDP is solved.
    polish : bool
        ``method="sdp"``: refine the rounded pose by Newton on the essential manifold;
        ``method="sdp", formulation="zhao", polish=False`` is the paper-exact Algorithm 1.
        The fast path always polishes (``polish=False`` is an error there).
    certify : bool, optional
        Compute the certificate (default: True for "fast", False for "sdp").
    init : (R, t), optional
        Start pose of the fast path's local solve (e.g. a RANSAC pose); R must be a rotation.
        ``method="sdp"`` does not use a start pose (an error).
    tol_rel, tol_abs : float
        Certified when the proved gap ≤ ``tol_rel · U + tol_abs`` (U: the certified upper
        bound of the cost; ``tol_abs=None``: automatic, at most ``1e-12 · Σᵢ min(wᵢ, median w)``,
        see :class:`npoint.core.CoreOptions`).
    rank_threshold : float
        Threshold on σ₂/σ₁ for the rank diagnostic of Theorem 2 (SDP only; not a proof).
    pure_rotation_threshold : float
        Threshold on the pure-rotation statistic (§4.1).
    solver_options : dict, optional
        Passed to the SDP backend (tolerances; ``solver=`` for cvxpy).
    options : CoreOptions, optional
        Settings of the compiled route (Newton, multiplier search); its tolerances are
        replaced by ``tol_rel``/``tol_abs``.

    Returns
    -------
    Estimate
        E, R, t, the cost of Eq. (7) at the returned pose, the certificate, the route
        (``path``, a :class:`npoint.Route`), timings, and the SDP diagnostics where an SDP was
        solved.

    Raises
    ------
    TypeError, ValueError
        For malformed input (shapes, non-real arrays, bad rows or weights, N < 8, bad
        options), naming what is wrong.
    SolverError
        When ``method="sdp"`` and the SDP solver fails.

    See Also
    --------
    npoint.solve_robust : matches with outliers.
    npoint.solve_many : many problems at once.
    npoint.verify.certify : an exact certificate, for any formulation.

    References
    ----------
    J. Zhao, "An Efficient Solution to Non-Minimal Case Essential Matrix Estimation", IEEE
    TPAMI 2020: Eq. (7), (13) (the problem), Eq. (11), (18), (20) and Algorithm 1
    (``method="sdp"``), Theorem 2 (the rank diagnostic). The ``adjugate`` relaxation:
    M. García-Salguero, J. Briales, J. González-Jiménez, "A Tighter Relaxation for the
    Relative Pose Problem Between Cameras", JMIV 2022.

    Examples
    --------
    >>> import npoint
    >>> scene = npoint.make_scene(100, noise_px=0.5, seed=0)
    >>> est = npoint.solve(scene.f1, scene.f2)
    >>> est.certified, str(est.path)
    (True, 'fast')
    >>> round(npoint.rotation_error_deg(scene.R, est.R), 3)
    0.045
    >>> paper = npoint.solve(scene.f1, scene.f2, method="sdp", polish=False)  # Algorithm 1
    >>> paper.rank_test.passed, paper.relative_gap > 1e-4    # the rank test passes, not tight
    (True, True)
    """
    t_start = time.perf_counter()
    # Python calls are what a solve costs most when the caches are cold (docs/notes/speed.md):
    # the default settings need no checks
    if (method == "fast" and polish is True and certify is None and options is None
            and tol_abs is None and tol_rel is TOL_REL and rank_threshold is RANK_THRESHOLD
            and pure_rotation_threshold is PURE_ROTATION_THRESHOLD):
        opts = core.DEFAULT
        if weights is None and init is None and formulation is None:
            # float64 (N, 3) arrays go straight to the core, which builds the Estimate;
            # None: anything else, checked below
            est = core.engine().estimate1(f1, f2, None, None, None, opts.settings, True, 0,
                                          PURE_ROTATION_THRESHOLD, Route.FAST, t_start)
            if type(est) is Estimate and est.certified:
                return est
            if est is not None:
                return _certified_or_escalated(f1, f2, None, est, None, backend,
                                               rank_threshold, pure_rotation_threshold,
                                               solver_options, opts, t_start)
    else:
        _check_options(polish, rank_threshold, pure_rotation_threshold, method, certify)
        opts = _core_options(options, tol_rel, tol_abs)
    f1, f2, w = as_pair(f1, f2, weights)
    if method == "sdp":
        if init is not None:
            raise ValueError("init is used by the fast path only (method='sdp' starts from "
                             "the SDP's rounded solution)")
        return _solve_sdp(f1, f2, w, formulations.get(formulation or "zhao"), backend, polish,
                          bool(certify), rank_threshold, pure_rotation_threshold,
                          solver_options or {}, opts, t_start)
    if not polish:
        raise ValueError("polish=False applies to method='sdp' only (the fast path is a "
                         "local solve)")
    if formulation is not None:
        formulations.get(formulation)  # a bad name is an error before any solve
    start = None if init is None else check_init(init)
    if certify is False:
        return _run_core(f1, f2, w, start, False, opts, pure_rotation_threshold, Route.FAST,
                         t_start)
    est = _run_core(f1, f2, w, start, True, opts, pure_rotation_threshold, Route.FAST, t_start)
    return _certified_or_escalated(f1, f2, w, est, formulation, backend, rank_threshold,
                                   pure_rotation_threshold, solver_options, opts, t_start)


def _certified_or_escalated(f1, f2, w, est, formulation, backend, rank_threshold, prt,
                            solver_options, opts, t_start) -> Estimate:
    """``est`` of the fast route when certified, else :func:`_escalate`; ``est`` may be the
    core's scalars of an input error (``Engine.estimate1``), raised here."""
    if type(est) is tuple:
        core.raise_for_error(est)
    if est.certified:
        return est
    return _escalate(f1, f2, w, est, formulations.get(formulation or "adjugate"), backend,
                     rank_threshold, prt, solver_options or {}, opts, t_start)


def check_init(init) -> tuple[np.ndarray, np.ndarray]:
    """``init=(R, t)`` as float arrays, R in SO(3) and t a unit vector, or a clear error.

    Parameters
    ----------
    init : (R, t)
        A rotation (3, 3) — within 1e-4 of SO(3), then projected onto it — and a non-zero
        translation (3,).

    Returns
    -------
    (R, t) : tuple of numpy.ndarray
        The rotation projected onto SO(3) and ``t / ‖t‖``.

    Raises
    ------
    TypeError
        ``init`` is not a pair of real numeric arrays.
    ValueError
        Wrong shapes, non-finite values, a zero t, or R not a rotation.
    """
    try:
        R0, t0 = (np.asarray(v) for v in init)
    except (TypeError, ValueError):
        raise TypeError("init must be a pair (R, t) of numeric arrays") from None
    from .problem import as_real_array

    R0, t0 = as_real_array(R0, "init R"), as_real_array(t0, "init t")
    if R0.shape != (3, 3) or t0.shape != (3,):
        raise ValueError(f"init must be (R (3, 3), t (3,)), got shapes {R0.shape}, {t0.shape}")
    if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(t0)) and np.linalg.norm(t0) > 0):
        raise ValueError("init must be finite with a non-zero t")
    return check_rotation(R0), t0 / np.linalg.norm(t0)


def _run_core(f1, f2, w, start, certify, opts, prt, path, t_start, *, mode="eight-point",
              **extra) -> Estimate:
    """One problem (f1, f2, w checked by :func:`as_pair`) through the core, as an Estimate
    (built by the binding, ``Engine.estimate1``, unless ``extra`` fields are given)."""
    if not extra:
        R0, t0 = core.start_arrays(start)
        est = core.engine().estimate1(f1, f2, w, R0, t0, opts.settings, certify,
                                      core.STARTS[mode], prt, path, t_start)
        if type(est) is tuple:
            core.raise_for_error(est)
        if est is None:  # as_pair's output always passes; a caller's unchecked arrays do not
            raise TypeError("f1 and f2 must be float64 arrays of one shape (N, 3)")
        return est
    R, t, E, lam, s = core.run_one(f1, f2, w, start, opts, certify, mode)  # by position: cheaper
    if s[_ERROR]:
        core.raise_for_error(s)
    # PendingCertificate.of(s, lam), without the call
    cert = core.PendingCertificate((s[_CERTIFIED] > 0, s, lam)) if certify else None
    timings = {"total": time.perf_counter() - t_start}
    return estimate_from_scalars(R, t, E, s, len(f1), cert, prt, timings, path, **extra)


_ERROR, _CERTIFIED, _COST, _IN_FRONT, _PURE, _INITIAL_COST, _ITERATIONS = (
    core.COL[k] for k in ("error", "certified", "cost", "in_front", "pure_rotation",
                          "initial_cost", "iterations"))


def estimate_from_scalars(R: np.ndarray, t: np.ndarray, E: np.ndarray, s, n: int,
                          cert: dict | core.PendingCertificate | None, prt: float,
                          timings: dict, path: str, **extra) -> Estimate:
    """The :class:`Estimate` of one problem from the core's pose and scalars.

    Parameters
    ----------
    R, t, E : ndarray
        The pose and ``[t]× R``.
    s : sequence of float
        The problem's scalars (:data:`npoint.core.SCALARS`).
    n : int
        Its number of correspondences.
    cert : dict, PendingCertificate or None
        Its certificate (:class:`npoint.core.PendingCertificate`, or the dict of
        :func:`npoint.core.certificate_from`), or None when none was computed.
    prt : float
        The pure-rotation threshold (§4.1).
    timings : dict
        Timings to store in the estimate.
    path : Route
        The route that produced the pose.
    **extra
        Further :class:`Estimate` fields (the SDP diagnostics of Algorithm 1).

    Returns
    -------
    Estimate
    """
    stat = s[_PURE]
    # the fields in the order of FAST_FIELDS (the one list of their names; the binding's
    # Engine.estimate1 fills the same ones)
    fields = dict(zip(FAST_FIELDS, (
        E, R, t, s[_COST], n, int(s[_IN_FRONT]), stat < prt, stat, s[_INITIAL_COST], path,
        int(s[_ITERATIONS]), cert, timings), strict=True))
    if extra:
        return Estimate(**fields, **extra)
    # without __init__ (the other fields at their defaults): keyword matching and 26
    # assignments cost ~4–6 µs of a solve with cold caches (docs/notes/speed.md)
    return Estimate._of_fields(fields)


def estimate_from_core(out: core.BatchOutput, b: int, cert: dict | None, prt: float,
                       timings: dict, path: str) -> Estimate:
    """The :class:`Estimate` of problem ``b`` of a :class:`core.BatchOutput`
    (:func:`estimate_from_scalars`).

    Parameters
    ----------
    out : BatchOutput
        The core's output for a batch.
    b : int
        The problem.
    cert : dict or None
        Its certificate (:func:`npoint.core.certificate_dict`), or None.
    prt : float
        The pure-rotation threshold (§4.1).
    timings : dict
        Timings to store in the estimate.
    path : Route
        The route that produced the pose.

    Returns
    -------
    Estimate
    """
    return estimate_from_scalars(out.R[b], out.t[b], out.E[b], out.s[b].tolist(),
                                 int(out.n_points[b]), cert, prt, timings, path)


def _escalate(f1, f2, w, est, form, backend, rank_threshold, prt, solver_options, opts,
              t_start) -> Estimate:
    """A second local start, then the SDP of ``form`` polished and certified by the core;
    else the best pose found, marked ``uncertified``."""
    best = est
    second = _run_core(f1, f2, w, None, True, opts, prt, Route.SECOND_START, t_start,
                       mode="second-eigenvector")
    if second.certified:
        return second
    if second.cost < best.cost:
        best = second
    try:
        sdp = _solve_sdp(f1, f2, w, form, backend, True, True, rank_threshold, prt,
                         solver_options, opts, time.perf_counter())
    except SolverError:
        sdp = None
    if sdp is not None and (sdp.certified or sdp.cost < best.cost):
        sdp.path = Route.SDP_ESCALATION if sdp.certified else Route.UNCERTIFIED
        sdp.method = "fast"
        sdp.timings["total"] = time.perf_counter() - t_start
        return sdp
    best.path = Route.UNCERTIFIED
    best.timings["total"] = time.perf_counter() - t_start
    return best


def _solve_sdp(f1, f2, w, form, backend, polish, certify, rank_threshold, prt, solver_options,
               opts, t_start) -> Estimate:
    """Algorithm 1: SDP (18) of ``form``, rounding (Eq. (20)), decomposition (step 6), then the
    core: Newton polishing (``polish``) and the certificate (``certify``) at the final pose."""
    from .sdp import solve_sdp

    prob = Problem.from_bearings(f1, f2, w)
    C0 = form.objective(prob.C_scaled)
    t_built = time.perf_counter()
    res = solve_sdp(form, C0, backend, **solver_options)
    t_sdp = time.perf_counter()
    if res.quality == "failed" or not np.all(np.isfinite(res.X)):
        raise SolverError(f"{backend} did not solve the SDP (status {res.status})")

    sv_e = np.linalg.svd(res.X[formulations.E_SLICE, formulations.E_SLICE], compute_uv=False)
    sv_t = None
    if form.t_slice is not None:
        sv_t = np.linalg.svd(res.X[form.t_slice, form.t_slice], compute_uv=False)
    ratio_e = float(sv_e[1] / sv_e[0]) if sv_e[0] > 0 else float("inf")
    ratio_t = None if sv_t is None else (float(sv_t[1] / sv_t[0]) if sv_t[0] > 0 else float("inf"))
    passed = ratio_e < rank_threshold and (ratio_t is None or ratio_t < rank_threshold)
    rank = RankTest(bool(passed), float(rank_threshold), ratio_e, ratio_t)

    dec = decompose(form.extract_e(res.X).reshape(3, 3), prob.f1, prob.f2)
    cost_rounded = prob.cost(skew(dec.t) @ dec.R)
    t_round = time.perf_counter()
    local = opts if polish else dataclasses.replace(opts, max_iter=0)
    est = _run_core(prob.f1, prob.f2, prob.weights, (dec.R, dec.t), certify, local, prt,
                    Route.SDP,
                    t_start, method="sdp", formulation=form.name, backend=backend,
                    polished=polish, sdp_value=res.primal_objective * prob.scale,
                    dual_value=res.dual_objective * prob.scale, singular_values_Xe=sv_e,
                    singular_values_Xt=sv_t, rank_test=rank, sdp_status=res.status,
                    sdp_quality=res.quality, sdp_iterations=res.iterations)
    est.cost_before_polish = cost_rounded
    t_end = time.perf_counter()
    est.timings = {"build": t_built - t_start, "sdp": t_sdp - t_built,
                   "sdp_solver": res.solve_time, "round": t_round - t_sdp,
                   "polish": t_end - t_round, "total": t_end - t_start}
    return est
