"""Problem data: validated correspondences, the matrix C of Eq. (9) / weighted Eq. (13) and the
algebraic residuals. Rows are normalised and checked, and C is formed, by the compiled core
(:mod:`npoint.core`): the one implementation every route uses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

F64 = np.dtype(np.float64)
"""The float64 dtype (compared by identity on the fast path of :func:`as_pair`)."""

MIN_POINTS = 8
"""The fewest correspondences (with positive weight) a problem may have: the N-point
problem of the paper is posed for N ≥ 8 (with fewer the data matrix C of Eq. (9) has a
null space larger than one, the 8-point start is undefined).
"""


def as_real_array(a, name: str) -> np.ndarray:
    """``a`` as a float64 array, or a ``TypeError`` if it is not real numeric.

    Complex values (whose imaginary part would be dropped), booleans, strings and objects are
    refused.

    Parameters
    ----------
    a : array_like
        The input.
    name : str
        How to call it in an error.

    Returns
    -------
    ndarray
        float64.

    Raises
    ------
    TypeError
    """
    arr = np.asarray(a)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be a real numeric array, got dtype {arr.dtype}")
    return arr.astype(np.float64, copy=False)


def as_rows(a, name: str, width: int = 3) -> np.ndarray:
    """A C-contiguous float64 (N, width) array, or a clear ``TypeError``/``ValueError``.

    Parameters
    ----------
    a : array_like
        The input.
    name : str
        How to call it in an error.
    width : int
        The number of columns (3 for bearings, 2 for pixels).

    Returns
    -------
    ndarray

    Raises
    ------
    TypeError, ValueError
    """
    arr = as_real_array(a, name)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {arr.shape}")
    return np.ascontiguousarray(arr)


def as_weights(weights, n: int) -> np.ndarray | None:
    """Optional per-point weights (Eq. (13)) as a float64 (N,) array.

    Their values (finite, non-negative, at least 8 positive) are checked by the core with the
    bearings.

    Parameters
    ----------
    weights : array_like or None
        The weights.
    n : int
        The number of correspondences.

    Returns
    -------
    ndarray or None

    Raises
    ------
    TypeError, ValueError
        Not real numbers, or not of shape (n,).
    """
    if weights is None:
        return None
    w = as_real_array(weights, "weights")
    if w.shape != (n,):
        raise ValueError(f"weights must have shape ({n},), got {w.shape}")
    return np.ascontiguousarray(w)


def as_pair(f1, f2, weights=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Shapes and types of a problem checked (values are the core's to check).

    Parameters
    ----------
    f1, f2 : (N, 3) array_like
        Bearings.
    weights : (N,) array_like, optional
        Weights.

    Returns
    -------
    (f1, f2, weights) : tuple
        float64 arrays (weights may be None); float64 (N, 3) arrays are returned as given, in
        any memory layout (the core's bindings copy a non-contiguous one).

    Raises
    ------
    TypeError, ValueError
    """
    if not (type(f1) is np.ndarray and type(f2) is np.ndarray and f1.dtype is F64
            and f2.dtype is F64 and f1.ndim == 2 and f1.shape[1] == 3 and f2.ndim == 2
            and f2.shape[1] == 3):  # else: the full checks, naming what is wrong
        f1, f2 = as_rows(f1, "f1"), as_rows(f2, "f2")
    if f1.shape != f2.shape:
        raise ValueError(f"f1 and f2 must have the same shape, got {f1.shape} and {f2.shape}")
    return f1, f2, None if weights is None else as_weights(weights, len(f1))


def validated(f1, f2, weights=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Unit bearings and weights of a problem, or an error naming what is wrong.

    Parameters
    ----------
    f1, f2 : (N, 3) array_like
        Bearings.
    weights : (N,) array_like, optional
        Weights.

    Returns
    -------
    (f1, f2, weights) : tuple
        Unit bearings (normalised by the core) and the weights (or None).

    Raises
    ------
    TypeError, ValueError
        Shapes and types, non-finite or zero rows, bad weights, fewer than
        :data:`MIN_POINTS` correspondences with positive weight.
    """
    from . import _core, core

    f1, f2, w = as_pair(f1, f2, weights)
    g1, g2, code, row = _core.validate(f1, f2, w)
    if code:
        raise ValueError(core.input_error(code, row))
    return g1, g2, w


def residuals(f1: np.ndarray, f2: np.ndarray, E: np.ndarray) -> np.ndarray:
    """Algebraic residuals ``f1ᵢᵀ E f2ᵢ`` of Eq. (6) (bearings as given, not normalised).

    Parameters
    ----------
    f1, f2 : (N, 3) array
        Bearings.
    E : (3, 3) array
        Essential matrix.

    Returns
    -------
    (N,) ndarray
        The cost of Eq. (7) is the sum of their squares (for unit bearings).
    """
    from . import _core

    return _core.residuals(as_rows(f1, "f1"), as_rows(f2, "f2"),
                           np.ascontiguousarray(E, dtype=np.float64))


def data_matrix(f1: np.ndarray, f2: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """``C = Σ wᵢ (f1ᵢ ⊗ f2ᵢ)(f1ᵢ ⊗ f2ᵢ)ᵀ`` (Eq. (9), weighted Eq. (13)) of the rows as given.

    Then ``eᵀ C e = Σ wᵢ (f1ᵢᵀ E f2ᵢ)²`` for ``e = vec(E)`` row-major (Eq. (3), (8)).

    Parameters
    ----------
    f1, f2 : (N, 3) array
        Bearings.
    weights : (N,) array, optional
        Weights.

    Returns
    -------
    (9, 9) ndarray
        Symmetric positive semidefinite.

    Examples
    --------
    >>> import numpy as np, npoint
    >>> sc = npoint.make_scene(30, 0.5, seed=0)
    >>> C = npoint.data_matrix(sc.f1, sc.f2)
    >>> e = sc.E.ravel()
    >>> bool(np.isclose(e @ C @ e, (npoint.residuals(sc.f1, sc.f2, sc.E) ** 2).sum()))
    True
    """
    from . import core

    f1, f2, w = as_pair(f1, f2, weights)
    return core.data_matrix(f1, f2, w)[0]


@dataclass(frozen=True)
class Problem:
    """Validated correspondences and the data matrix C.

    ``C_scaled = C / scale`` with ``scale = trace(C) ≈ Σ wᵢ`` (unit bearings) is what the SDP
    sees: its trace is 1 for any N and any weight scale, so SDP tolerances mean the same
    thing everywhere. Costs reported to users are in the unscaled units of Eq. (7).

    Attributes
    ----------
    f1, f2 : (N, 3) ndarray
        Unit bearings.
    weights : (N,) ndarray or None
        Weights.
    C : (9, 9) ndarray
        Eq. (9)/(13).
    scale : float
        trace(C).
    """

    f1: np.ndarray
    f2: np.ndarray
    weights: np.ndarray | None
    C: np.ndarray
    scale: float

    @classmethod
    def from_bearings(cls, f1, f2, weights=None) -> Problem:
        """Validate the correspondences and form C.

        Parameters
        ----------
        f1, f2 : (N, 3) array_like
            Bearings.
        weights : (N,) array_like, optional
            Weights.

        Returns
        -------
        Problem

        Raises
        ------
        TypeError, ValueError
            As :func:`validated`.
        """
        from . import core

        f1, f2, w = validated(f1, f2, weights)
        C = core.data_matrix(f1, f2, w)[0]
        return cls(f1, f2, w, C, float(np.trace(C)))

    @property
    def n(self) -> int:
        """N, the number of correspondences."""
        return len(self.f1)

    @property
    def C_scaled(self) -> np.ndarray:
        """C / trace(C): the objective the SDP sees."""
        return self.C / self.scale

    def cost(self, E: np.ndarray) -> float:
        """Algebraic error of Eq. (7) (weighted: Eq. (13)), ``Σ wᵢ (f1ᵢᵀ E f2ᵢ)²``.

        Parameters
        ----------
        E : (3, 3) array
            Essential matrix.

        Returns
        -------
        float
        """
        r = residuals(self.f1, self.f2, E)
        r2 = r * r
        return float(r2.sum() if self.weights is None else self.weights @ r2)
