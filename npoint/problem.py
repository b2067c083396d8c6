"""Problem data: the matrix C of Eq. (9) / weighted Eq. (13) and the algebraic residuals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import normalize_bearings

MIN_POINTS = 8


def kron_rows(f1: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """Rows ``(f1ᵢ ⊗ f2ᵢ)ᵀ`` so that ``f1ᵢᵀ E f2ᵢ = rowᵢ · vec(E)`` (row-major vec, Eq. (3))."""
    return (f1[:, :, None] * f2[:, None, :]).reshape(len(f1), 9)


def data_matrix(f1: np.ndarray, f2: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """``C = Σ wᵢ (fᵢ ⊗ f′ᵢ)(fᵢ ⊗ f′ᵢ)ᵀ`` (Eq. (9), weighted Eq. (13)); vectorised."""
    M = kron_rows(f1, f2)
    MW = M if weights is None else M * weights[:, None]
    C = MW.T @ M
    return 0.5 * (C + C.T)


def residuals(f1: np.ndarray, f2: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Algebraic residuals ``f1ᵢᵀ E f2ᵢ`` of Eq. (6)."""
    return np.einsum("ij,jk,ik->i", f1, np.asarray(E, dtype=float), f2)


def check_weights(weights, n: int) -> np.ndarray | None:
    """Validate optional per-point weights (Eq. (13)): finite, non-negative, shape (N,)."""
    if weights is None:
        return None
    w = np.asarray(weights)
    if w.dtype == object or not np.issubdtype(w.dtype, np.number):
        raise TypeError(f"weights must be numeric, got dtype {w.dtype}")
    w = w.astype(float)
    if w.shape != (n,):
        raise ValueError(f"weights must have shape ({n},), got {np.shape(weights)}")
    if not np.all(np.isfinite(w)):
        raise ValueError("weights contain NaN or inf")
    if np.any(w < 0):
        raise ValueError(f"weights must be non-negative (row {int(np.flatnonzero(w < 0)[0])})")
    return w


def validated(f1, f2, weights=None, min_points: int = MIN_POINTS):
    """Unit bearings ``(f1, f2)`` and weights (or None), or a ``ValueError``/``TypeError``
    naming what is wrong: shapes, non-finite or zero rows, bad weights, fewer than
    ``min_points`` correspondences with positive weight."""
    f1 = normalize_bearings(f1, "f1")
    f2 = normalize_bearings(f2, "f2")
    if f1.shape != f2.shape:
        raise ValueError(f"f1 and f2 must have the same shape, got {f1.shape} and {f2.shape}")
    w = check_weights(weights, len(f1))
    n_active = len(f1) if w is None else int(np.count_nonzero(w > 0))
    if n_active < min_points:
        raise ValueError(
            f"need at least {min_points} correspondences with positive weight, got {n_active}"
        )
    return f1, f2, w


@dataclass(frozen=True)
class Problem:
    """Validated correspondences and the data matrix C.

    ``C_scaled = C / scale`` with ``scale = trace(C) = Σ wᵢ`` (unit bearings) is what the
    solvers see: its trace is 1 for any N and any weight scale, so SDP tolerances mean the
    same thing everywhere. Costs reported to users are in the unscaled units of Eq. (7).
    """

    f1: np.ndarray
    f2: np.ndarray
    weights: np.ndarray | None
    C: np.ndarray
    scale: float

    @classmethod
    def from_bearings(
        cls, f1, f2, weights=None, *, min_points: int = MIN_POINTS
    ) -> Problem:
        f1, f2, w = validated(f1, f2, weights, min_points)
        return cls.from_validated(f1, f2, w)

    @classmethod
    def from_validated(cls, f1: np.ndarray, f2: np.ndarray, w: np.ndarray | None) -> Problem:
        """From the output of :func:`validated` (no checks repeated)."""
        C = data_matrix(f1, f2, w)
        scale = float(np.trace(C))
        if not scale > 0:
            raise ValueError("all weights are zero")
        return cls(f1, f2, w, C, scale)

    @property
    def n(self) -> int:
        return len(self.f1)

    @property
    def C_scaled(self) -> np.ndarray:
        return self.C / self.scale

    def cost(self, E: np.ndarray) -> float:
        """Algebraic error of Eq. (7) (weighted: Eq. (13)), ``eᵀ C e``."""
        e = np.asarray(E, dtype=float).reshape(9)
        return float(e @ self.C @ e)
