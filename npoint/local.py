"""Local minimisation of the algebraic error (Eq. (7)) on the essential manifold.

The cost ``f(R, t) = eᵀ C e`` with ``E = [t]× R`` is minimised by Levenberg–Marquardt over
the 5-dimensional manifold SO(3) × S²: ``R ← R exp([ω]×)``, ``t ← normalize(t + B δ)`` with
B an orthonormal basis of the tangent plane of S² at t. Only the 9×9 matrix C is used, so an
iteration costs the same for any N. Also the 8-point initialisation: the eigenvector of the
smallest eigenvalue of C projected to the manifold (Hartley, "In defence of the 8-point
algorithm").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import skew, so3_exp

_GENERATORS = skew(np.eye(3))  # [g_k]× for the three axes


@dataclass(frozen=True)
class LocalResult:
    R: np.ndarray
    t: np.ndarray
    cost: float
    initial_cost: float
    iterations: int
    gradient_norm: float
    converged: bool


def eight_point(C: np.ndarray) -> np.ndarray:
    """Linear least-squares E (smallest eigenvector of C) projected to the normalised
    essential manifold (singular values 1, 1, 0; ‖E‖_F² = 2)."""
    _, V = np.linalg.eigh(C)
    U, _, Vt = np.linalg.svd(V[:, 0].reshape(3, 3))
    return U @ np.diag([1.0, 1.0, 0.0]) @ Vt


def _tangent_basis(t: np.ndarray) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if abs(t[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = np.cross(t, a)
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(t, b1)])


def _jacobian(R: np.ndarray, t: np.ndarray, B: np.ndarray) -> np.ndarray:
    """∂vec(E)/∂(ω, δ) at (R, t): columns [t]×R[g_k]× and [b_j]×R (9×5)."""
    TR = skew(t) @ R
    cols = [(TR @ G).ravel() for G in _GENERATORS]
    cols += [(skew(B[:, j]) @ R).ravel() for j in range(2)]
    return np.column_stack(cols)


def _cost(C, R, t) -> float:
    e = (skew(t) @ R).ravel()
    return float(e @ C @ e)


def refine(
    C: np.ndarray,
    R: np.ndarray,
    t: np.ndarray,
    *,
    max_iter: int = 100,
    grad_tol: float = 1e-15,
) -> LocalResult:
    """Levenberg–Marquardt on SO(3) × S² from (R, t); never returns a higher cost.

    ``C`` should be scaled (e.g. unit trace, :attr:`Problem.C_scaled`) so that ``grad_tol``
    is meaningful; it is an absolute tolerance on the Riemannian gradient norm.
    """
    R = np.asarray(R, float)
    t = np.asarray(t, float) / np.linalg.norm(t)
    f = f0 = _cost(C, R, t)
    mu = 1e-6 * max(np.trace(C), 1e-300)
    g_norm = np.inf
    it = 0
    converged = False
    for it in range(1, max_iter + 1):
        B = _tangent_basis(t)
        J = _jacobian(R, t, B)
        e = (skew(t) @ R).ravel()
        CJ = C @ J
        g = 2.0 * CJ.T @ e
        H = 2.0 * J.T @ CJ
        g_norm = float(np.linalg.norm(g))
        if g_norm <= grad_tol:
            converged = True
            break
        improved = False
        for _ in range(30):
            step = np.linalg.solve(H + mu * np.eye(5), -g)
            R_new = R @ so3_exp(step[:3])
            t_new = t + B @ step[3:]
            t_new /= np.linalg.norm(t_new)
            f_new = _cost(C, R_new, t_new)
            if f_new <= f:
                improved = True
                break
            mu *= 10.0
        if not improved:
            converged = True  # no decrease possible at double precision
            break
        small = np.linalg.norm(step) < 1e-14 or f - f_new <= 1e-16 * f
        R, t, f = R_new, t_new, f_new
        mu = max(mu / 10.0, 1e-12 * np.trace(C))
        if small:
            converged = True
            break
    U, _, Vt = np.linalg.svd(R)
    R = U @ Vt
    return LocalResult(R, t, _cost(C, R, t), f0, it, g_norm, converged)
