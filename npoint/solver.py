"""Relative pose: Algorithm 1 (``method="sdp"``) and the certified fast path (default).

The fast path (``method="fast"``) never calls an interior-point solver on the common route:
8-point initialisation (or the caller's pose), damped Newton on SO(3) × S² (:mod:`local`),
then the error-bounded certificate of :mod:`fastcert` for the ``adjugate`` relaxation. Only
when that does not certify does it escalate: a second local start, then the full SDP of the
formulation (polished), then it returns the best pose found marked not certified.
"""

from __future__ import annotations

import time

import numpy as np

from . import fastpath, formulations
from .estimate import Estimate, RankTest
from .fastcert import fast_certificate
from .geometry import (
    check_rotation,
    decompose,
    pose_candidates,
    pure_rotation_statistic,
    skew,
    triangulate_depths,
)
from .local import eight_point, refine
from .problem import Problem, validated
from .sdp import solve_sdp

RANK_THRESHOLD = 1e-5
"""Default threshold on σ₂/σ₁ of X_e and X_t for the rank diagnostic of Theorem 2.

The paper uses 1e-6 on σ₂ (with σ₁ ≈ 2) for SDPA; with clarabel at the tolerances of
:mod:`npoint.sdp.clarabel_backend` noise-free instances give σ₂/σ₁ up to ~5e-6. The test is
a diagnostic only: it passes on scenes where (11) is not tight (docs/notes/sdp-accuracy.md)."""

PURE_ROTATION_THRESHOLD = 5e-3
"""Default threshold on the pure-rotation statistic (mean sine of the parallax, §7.2.3).

At 0.5 px noise and 800 px focal length the statistic of a pure rotation is ~1e-3; a
translation of 2 with points at depth 4–8 gives ~0.2."""


class SolverError(RuntimeError):
    """The SDP solver returned no usable solution."""


METHODS = ("fast", "sdp")


def _check_options(polish, rank_threshold, pure_rotation_threshold, method):
    if not isinstance(polish, bool):
        raise TypeError("polish must be True or False")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    for name, v in (("rank_threshold", rank_threshold),
                    ("pure_rotation_threshold", pure_rotation_threshold)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")


def solve(
    f1,
    f2,
    weights=None,
    *,
    method: str = "fast",
    formulation: str | None = None,
    backend: str = "clarabel",
    polish: bool = True,
    certify: bool | None = None,
    init: tuple[np.ndarray, np.ndarray] | None = None,
    rank_threshold: float = RANK_THRESHOLD,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
    solver_options: dict | None = None,
) -> Estimate:
    """Certifiably optimal relative pose from N ≥ 8 bearing correspondences.

    Parameters
    ----------
    f1, f2 : (N, 3) bearing vectors with ``f1ᵢᵀ E f2ᵢ = 0`` (rows are normalised; a zero or
        non-finite row is a ``ValueError``).
    weights : optional (N,) non-negative weights (Eq. (13)).
    method : ``"fast"`` (default: local solve + certificate, escalating when needed) or
        ``"sdp"`` (Algorithm 1: the relaxation (18) of ``formulation``, rounded by Eq. (20)).
    formulation : QCQP of the SDP — ``"zhao"`` (Eq. (11), default for ``method="sdp"``),
        ``"ert"`` (10), ``"eg"`` (37), ``"right"``, ``"both"``, ``"adjugate"`` (default for the
        fast path's certificate and escalation).
    backend : ``"clarabel"`` (default), ``"cvxpy"`` or ``"sdpa"``.
    polish : ``method="sdp"`` only: refine the rounded pose by Newton on the essential
        manifold; ``method="sdp", formulation="zhao", polish=False`` is the paper-exact
        Algorithm 1.
    certify : compute the fast certificate (default: True for "fast", False for "sdp").
    init : ``(R, t)`` to start the local solve from (fast path), e.g. the previous iterate.
    rank_threshold : threshold on σ₂/σ₁ for the rank diagnostic of Theorem 2.
    pure_rotation_threshold : threshold on the pure-rotation statistic (§4.1).
    solver_options : passed to the SDP backend (tolerances; ``solver=`` for cvxpy).

    Returns
    -------
    Estimate with E, R, t, the cost of Eq. (7) at the returned pose, the certificate (fast
    path), the SDP value and rank diagnostic (SDP path) and timings.
    """
    _check_options(polish, rank_threshold, pure_rotation_threshold, method)
    t_start = time.perf_counter()
    if method == "sdp":
        prob = Problem.from_bearings(f1, f2, weights)
        form = formulations.get(formulation or "zhao")
        est = _solve_sdp(prob, form, backend, polish, rank_threshold, pure_rotation_threshold,
                         solver_options or {}, t_start)
        if certify:
            _attach_certificate(est, prob, "adjugate")
        return est
    form = formulations.get(formulation or "adjugate")
    f1, f2, w = validated(f1, f2, weights)
    if init is not None:
        init = check_init(init)
    if form.name == "adjugate":
        est = _solve_compiled(f1, f2, w, init, certify is not False, pure_rotation_threshold,
                              t_start)
        if est.certified or certify is False:
            return est
        start = (est.R, est.t, est.local_iterations, est.cost_before_polish)
    else:
        start = None
    return _solve_fast(Problem.from_validated(f1, f2, w), form, backend, init, start,
                       certify is not False, rank_threshold, pure_rotation_threshold,
                       solver_options or {}, t_start)


def check_init(init):
    """``init=(R, t)`` as float arrays, R in SO(3) and t non-zero, or a clear error."""
    try:
        R0, t0 = (np.asarray(v, dtype=float) for v in init)
    except (TypeError, ValueError):
        raise TypeError("init must be a pair (R, t) of numeric arrays") from None
    if R0.shape != (3, 3) or t0.shape != (3,):
        raise ValueError(f"init must be (R (3, 3), t (3,)), got shapes {R0.shape}, {t0.shape}")
    if not (np.all(np.isfinite(R0)) and np.all(np.isfinite(t0)) and np.linalg.norm(t0) > 0):
        raise ValueError("init must be finite with a non-zero t")
    return check_rotation(R0), t0


def _solve_compiled(f1, f2, w, init, certify, pure_rotation_threshold, t_start) -> Estimate:
    """The common route: the compiled 8-point/Newton/certificate kernel (:mod:`fastpath`)."""
    n = len(f1)
    ww = np.ones(n) if w is None else w
    if init is None:
        out = fastpath.run(f1, f2, ww, np.array([0, n]))
    else:
        out = fastpath.run(f1, f2, ww, np.array([0, n]), init[0][None], init[1][None],
                           np.array([True]))
    if not out.col("SCALE")[0] > 0:
        raise ValueError("all weights are zero")
    cert = fastpath.certificate_dict(out, 0) if certify else None
    t_end = time.perf_counter()
    return estimate_from_kernel(out, 0, cert, pure_rotation_threshold,
                                {"total": t_end - t_start}, "fast")


def estimate_from_kernel(out, b: int, cert: dict | None, pure_rotation_threshold: float,
                         timings: dict, path: str) -> Estimate:
    """The :class:`Estimate` of problem ``b`` of a :class:`fastpath.BatchOutput`."""
    R, t, sc = out.R[b], out.t[b], out.s[b]
    k, _ = fastpath._engine()
    stat = float(sc[k.S_PUREROT])
    return Estimate(
        E=skew(t) @ R, R=R, t=t, cost=float(sc[k.S_COST] * sc[k.S_SCALE]),
        cost_before_polish=float(sc[k.S_COST0]), sdp_value=None, dual_value=None,
        singular_values_Xe=None, singular_values_Xt=None, rank_test=None,
        pure_rotation=bool(stat < pure_rotation_threshold), pure_rotation_statistic=stat,
        n_points=int(out.n_points[b]), n_in_front=int(sc[k.S_FRONT]), backend="none",
        formulation="adjugate", polished=True, sdp_status="", sdp_iterations=0,
        timings=timings, local_iterations=int(sc[k.S_ITER]), method="fast", path=path,
        certificate=cert,
    )


def _attach_certificate(est: Estimate, prob: Problem, formulation: str) -> None:
    t0 = time.perf_counter()
    fc = fast_certificate(prob.C_scaled, prob.scale, est.R, est.t, formulation=formulation)
    est.certificate = fc.to_dict()
    est.timings["certify"] = time.perf_counter() - t0
    est.timings["total"] = est.timings.get("total", 0.0) + est.timings["certify"]


def _finish(prob, R, t):
    """Cheirality-consistent (R, t) for E = [t]×R, and the per-pose diagnostics."""
    E = skew(t) @ R
    dec = decompose(E, prob.f1, prob.f2)
    R, t = dec.R, dec.t
    E = skew(t) @ R
    stat = pure_rotation_statistic(prob.f1, prob.f2, R)
    return E, R, t, dec.n_in_front, stat


def _second_start(C: np.ndarray, prob: Problem):
    """A different basin: the second-smallest eigenvector of C projected to the manifold."""
    _, V = np.linalg.eigh(C)
    U, _, Vt = np.linalg.svd(V[:, 1].reshape(3, 3))
    dec = decompose(U @ np.diag([1.0, 1.0, 0.0]) @ Vt, prob.f1, prob.f2)
    return dec.R, dec.t


def _solve_fast(prob, form, backend, init, start, certify, rank_threshold,
                pure_rotation_threshold, solver_options, t_start) -> Estimate:
    """The fast path in numpy (:mod:`local`, :mod:`fastcert`), and the escalation: a second
    local start, then the SDP. ``start = (R, t, iterations, initial cost)`` continues from a
    pose the compiled kernel could not certify."""
    C = prob.C_scaled
    t_built = time.perf_counter()
    if start is not None:
        R, t, iterations, cost0 = start
    else:
        if init is not None:
            R0, t0 = init
        else:  # any of the four factorisations: the cost depends on E only, and _finish
            R0, t0 = pose_candidates(eight_point(C))[0]  # picks the cheirality at the end
        cost0 = float(prob.cost(skew(t0 / np.linalg.norm(t0)) @ R0))
        loc = refine(C, R0, t0)
        R, t, iterations = loc.R, loc.t, loc.iterations
    cost_local = prob.cost(skew(t) @ R)
    t_local = time.perf_counter()
    # the numpy certificate (closed form, then clarabel's tiny SDP) on the kernel's pose
    path = "fast" if start is None else "fast-numpy-certificate"
    cert, sdp_est = None, None
    if certify:
        cert = fast_certificate(C, prob.scale, R, t, formulation=form.name)
        if not cert.certified:
            loc2 = refine(C, *_second_start(C, prob))
            iterations += loc2.iterations
            if loc2.cost * prob.scale < cost_local:
                R, t = loc2.R, loc2.t
            cert2 = fast_certificate(C, prob.scale, R, t, formulation=form.name)
            path, cert = "fast-second-start", cert2
        if not cert.certified:
            sdp_est = _solve_sdp(prob, form, backend, True, rank_threshold,
                                 pure_rotation_threshold, solver_options, time.perf_counter())
            if sdp_est.cost < prob.cost(skew(t) @ R):
                R, t = sdp_est.R, sdp_est.t
            cert = fast_certificate(C, prob.scale, R, t, formulation=form.name)
            path = "sdp-escalation" if cert.certified else "uncertified"
    t_cert = time.perf_counter()
    E, R, t, n_front, stat = _finish(prob, R, t)
    t_end = time.perf_counter()
    timings = {"build": t_built - t_start, "local": t_local - t_built,
               "certify": t_cert - t_local, "total": t_end - t_start}
    return Estimate(
        E=E, R=R, t=t, cost=prob.cost(E), cost_before_polish=cost0,
        sdp_value=None if sdp_est is None else sdp_est.sdp_value,
        dual_value=None if sdp_est is None else sdp_est.dual_value,
        singular_values_Xe=None if sdp_est is None else sdp_est.singular_values_Xe,
        singular_values_Xt=None if sdp_est is None else sdp_est.singular_values_Xt,
        rank_test=None if sdp_est is None else sdp_est.rank_test,
        pure_rotation=bool(stat < pure_rotation_threshold), pure_rotation_statistic=stat,
        n_points=prob.n, n_in_front=n_front, backend=backend if sdp_est else "none",
        formulation=form.name, polished=True,
        sdp_status="" if sdp_est is None else sdp_est.sdp_status,
        sdp_iterations=0 if sdp_est is None else sdp_est.sdp_iterations,
        timings=timings, local_iterations=iterations, method="fast", path=path,
        certificate=None if cert is None else cert.to_dict(),
    )


def _solve_sdp(prob, form, backend, polish, rank_threshold, pure_rotation_threshold,
               solver_options, t_start) -> Estimate:
    """Algorithm 1: SDP (18) of ``form``, rounding (Eq. (20)), decomposition, polishing."""
    C0 = form.objective(prob.C_scaled)
    t_built = time.perf_counter()

    res = solve_sdp(form, C0, backend, **solver_options)
    t_sdp = time.perf_counter()
    if not np.all(np.isfinite(res.X)):
        raise SolverError(f"{backend} returned no solution (status {res.status})")

    sv_e = np.linalg.svd(res.X[formulations.E_SLICE, formulations.E_SLICE], compute_uv=False)
    sv_t = None
    if form.t_slice is not None:
        sv_t = np.linalg.svd(res.X[form.t_slice, form.t_slice], compute_uv=False)
    ratio_e = float(sv_e[1] / sv_e[0]) if sv_e[0] > 0 else float("inf")
    ratio_t = None if sv_t is None else (float(sv_t[1] / sv_t[0]) if sv_t[0] > 0 else float("inf"))
    passed = ratio_e < rank_threshold and (ratio_t is None or ratio_t < rank_threshold)
    rank = RankTest(bool(passed), float(rank_threshold), ratio_e, ratio_t)

    E_sdp = form.extract_e(res.X).reshape(3, 3)
    dec = decompose(E_sdp, prob.f1, prob.f2)
    R, t = dec.R, dec.t
    cost_rounded = prob.cost(skew(t) @ R)
    t_round = time.perf_counter()

    local_iterations = 0
    if polish:
        loc = refine(prob.C_scaled, R, t)
        R, t, local_iterations = loc.R, loc.t, loc.iterations
    t_polish = time.perf_counter()

    E = skew(t) @ R
    d1, d2 = triangulate_depths(prob.f1, prob.f2, R, t)
    stat = pure_rotation_statistic(prob.f1, prob.f2, R)
    t_end = time.perf_counter()
    return Estimate(
        E=E,
        R=R,
        t=t,
        cost=prob.cost(E),
        cost_before_polish=cost_rounded,
        sdp_value=res.primal_objective * prob.scale,
        dual_value=res.dual_objective * prob.scale,
        singular_values_Xe=sv_e,
        singular_values_Xt=sv_t,
        rank_test=rank,
        pure_rotation=bool(stat < pure_rotation_threshold),
        pure_rotation_statistic=stat,
        n_points=prob.n,
        n_in_front=int(np.count_nonzero((d1 > 0) & (d2 > 0))),
        backend=backend,
        formulation=form.name,
        polished=polish,
        sdp_status=res.status,
        sdp_iterations=res.iterations,
        timings={
            "build": t_built - t_start,
            "sdp": t_sdp - t_built,
            "sdp_solver": res.solve_time,
            "round": t_round - t_sdp,
            "polish": t_polish - t_round,
            "total": t_end - t_start,
        },
        local_iterations=local_iterations,
    )
