"""SDPA through sdpa-python (the solver of the paper, §7.1); extra ``sdpa``.

sdpa-python solves the conic LP ``min cᵀx s.t. Ax − b ∈ J, x ∈ K`` with dual
``max bᵀy s.t. c − Aᵀy ∈ K*``. With ``K.s = (n,)`` (x = vec X), ``J.f = m`` (equalities),
``A`` rows ``vec(Aᵢ)ᵀ`` and ``c = vec(C₀)``, y is exactly λ of Eq. (19).
"""

from __future__ import annotations

import time

import numpy as np

from ..formulations import Formulation
from .base import SDPResult

DEFAULTS = {"epsilonStar": 1e-8, "epsilonDash": 1e-8}
"""SDPA (double precision) reports ``pdFEAS`` and "primal < dual" below 1e-8 on these
problems; its tolerances are relative to max(1, |objective|), so values ~5e-7 are only
accurate to ~1e-2 relative (docs/notes/sdp-accuracy.md)."""


def check_available() -> None:
    import sdpap  # noqa: F401


def solve(form: Formulation, C0: np.ndarray, *, verbose: bool = False, **options) -> SDPResult:
    import scipy.sparse as sp
    import sdpap

    n, m = form.n, form.m
    A = sp.csr_matrix(form.A.reshape(m, n * n))
    b = sp.csr_matrix(form.b.reshape(m, 1))
    c = sp.csr_matrix(C0.reshape(n * n, 1))
    K = sdpap.SymCone(s=(n,))
    J = sdpap.SymCone(f=m)
    opts = {**DEFAULTS, **options}
    if not verbose:
        opts.setdefault("print", "no")
    t0 = time.perf_counter()
    x, y, info, timeinfo, sdpainfo = sdpap.solve(A, b, c, K, J, opts)
    wall = time.perf_counter() - t0
    X = np.asarray(x.todense() if sp.issparse(x) else x, dtype=float).reshape(n, n)
    lam = np.asarray(y.todense() if sp.issparse(y) else y, dtype=float).ravel()
    phase = str(sdpainfo.get("phasevalue", info.get("phasevalue", "")))
    return SDPResult(
        X=0.5 * (X + X.T),
        lam=lam,
        primal_objective=float(np.sum(C0 * X)),
        dual_objective=float(form.b @ lam),
        status=phase,
        optimal=phase == "pdOPT",
        iterations=int(sdpainfo.get("iteration", 0)),
        solve_time=float(timeinfo.get("sdpa", wall)),
        backend="sdpa",
        solver="sdpa",
        info={"wall_time": wall},
    )
