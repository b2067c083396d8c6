"""The scaled half-vectorisation used by clarabel's PSDTriangleConeT.

``svec`` stacks the upper triangle column by column, off-diagonals times √2, so that
``svec(A)·svec(B) = ⟨A, B⟩`` for symmetric A, B.
"""

from __future__ import annotations

import numpy as np


def triu_indices_colwise(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the upper triangle in column-major order."""
    lower_rows, lower_cols = np.tril_indices(n)  # (i ≥ j) row by row = (j ≤ i) column by column
    return lower_cols, lower_rows


def svec_weights(n: int) -> np.ndarray:
    r, c = triu_indices_colwise(n)
    return np.where(r == c, 1.0, np.sqrt(2.0))


def svec(A: np.ndarray) -> np.ndarray:
    """svec of a symmetric (n, n) matrix, or of a stack (..., n, n)."""
    n = A.shape[-1]
    r, c = triu_indices_colwise(n)
    return A[..., r, c] * svec_weights(n)


def smat(v: np.ndarray, n: int) -> np.ndarray:
    """Inverse of :func:`svec`."""
    r, c = triu_indices_colwise(n)
    vals = v / svec_weights(n)
    M = np.zeros((n, n))
    M[r, c] = vals
    M[c, r] = vals
    return M
