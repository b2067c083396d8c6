"""The backend interface: :func:`solve_sdp` dispatches to ``npoint.sdp.<backend>``."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

import numpy as np

from ..formulations import Formulation

BACKENDS = ("clarabel", "cvxpy", "sdpa")
_MODULES = {"clarabel": "clarabel_backend", "cvxpy": "cvxpy_backend", "sdpa": "sdpa_backend"}


@dataclass
class SDPResult:
    """Solution of the SDP (18) and its dual (19) in the paper's sign conventions."""

    X: np.ndarray
    lam: np.ndarray
    primal_objective: float
    dual_objective: float
    status: str
    optimal: bool
    iterations: int
    solve_time: float
    backend: str
    solver: str
    info: dict = field(default_factory=dict)


def available_backends() -> list[str]:
    """Backends whose solver package imports on this machine."""
    out = []
    for name in BACKENDS:
        try:
            _module(name).check_available()
        except ImportError:
            continue
        out.append(name)
    return out


def _module(name: str):
    if not isinstance(name, str):
        raise TypeError(f"backend must be a name, got {type(name).__name__}")
    if name not in _MODULES:
        raise ValueError(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}")
    return importlib.import_module(f"{__package__}.{_MODULES[name]}")


def solve_sdp(
    form: Formulation, C0: np.ndarray, backend: str = "clarabel", **options
) -> SDPResult:
    """Solve the relaxation of ``form`` with objective ``C₀`` using ``backend``.

    ``options`` are passed to the backend (tolerances, solver name for cvxpy, verbosity).
    """
    mod = _module(backend)
    try:
        mod.check_available()
    except ImportError as exc:
        raise ValueError(f"backend {backend!r} is not installed: {exc}") from None
    return mod.solve(form, np.asarray(C0, dtype=float), **options)
