"""Algorithm 1 (weighted N-point method) with optional local polishing."""

from __future__ import annotations

import time

import numpy as np

from . import formulations
from .estimate import Estimate, RankTest
from .geometry import decompose, pure_rotation_statistic, skew, triangulate_depths
from .local import refine
from .problem import Problem
from .sdp import solve_sdp

RANK_THRESHOLD = 1e-5
"""Default threshold on σ₂/σ₁ of X_e and X_t for the rank diagnostic of Theorem 2.

The paper uses 1e-6 on σ₂ (with σ₁ ≈ 2) for SDPA; clarabel at the default tolerances of
:mod:`npoint.sdp.clarabel_backend` returns σ₂/σ₁ ≲ 1e-7 on tight noise-free instances
(measured in ``docs/notes/rank-threshold.md``)."""

PURE_ROTATION_THRESHOLD = 5e-3
"""Default threshold on the pure-rotation statistic (mean sine of the parallax, §7.2.3).

At 0.5 px noise and 800 px focal length the statistic of a pure rotation is ~1e-3; a
translation of 2 with points at depth 4–8 gives ~0.2."""


class SolverError(RuntimeError):
    """The SDP solver returned no usable solution."""


def solve(
    f1,
    f2,
    weights=None,
    *,
    formulation: str = "zhao",
    backend: str = "clarabel",
    polish: bool = True,
    rank_threshold: float = RANK_THRESHOLD,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
    solver_options: dict | None = None,
) -> Estimate:
    """Certifiable relative pose from N ≥ 8 bearing correspondences (Algorithm 1).

    Parameters
    ----------
    f1, f2 : (N, 3) bearing vectors with ``f1ᵢᵀ E f2ᵢ = 0`` (rows are normalised; a zero or
        non-finite row is a ``ValueError``).
    weights : optional (N,) non-negative weights (Eq. (13)).
    formulation : ``"zhao"`` (Eq. (11), default), ``"ert"`` (Eq. (10)) or ``"eg"`` (Eq. (37)).
    backend : ``"clarabel"`` (default), ``"cvxpy"`` or ``"sdpa"``.
    polish : refine the rounded pose by Levenberg–Marquardt on the essential manifold;
        ``False`` is the paper-exact Algorithm 1.
    rank_threshold : threshold on σ₂/σ₁ for the rank diagnostic of Theorem 2.
    pure_rotation_threshold : threshold on the pure-rotation statistic (§4.1).
    solver_options : passed to the backend (tolerances; ``solver=`` for cvxpy).

    Returns
    -------
    Estimate with E, R, t, the cost of Eq. (7) at the returned pose, the SDP value, the
    singular values of X_e and X_t, the rank diagnostic, the pure-rotation flag and timings.
    """
    if not isinstance(polish, bool):
        raise TypeError("polish must be True or False")
    for name, v in (("rank_threshold", rank_threshold),
                    ("pure_rotation_threshold", pure_rotation_threshold)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    t_start = time.perf_counter()
    prob = Problem.from_bearings(f1, f2, weights)
    form = formulations.get(formulation)
    C0 = form.objective(prob.C_scaled)
    t_built = time.perf_counter()

    res = solve_sdp(form, C0, backend, **(solver_options or {}))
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
