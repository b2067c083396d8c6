"""Two-view geometry in the conventions of DESIGN.md.

* bearings ``f1``, ``f2``: (N, 3) unit vectors; ``f1ᵀ E f2 = 0`` (Eq. (6));
* ``E = [t]× R`` (Eq. (1)); ``R`` maps view-2 vectors into view 1; ``t`` is the centre of
  camera 2 in the frame of camera 1, ``‖t‖ = 1``; a world point satisfies
  ``X₁ = R X₂ + b t`` for some baseline ``b > 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def skew(v: np.ndarray) -> np.ndarray:
    """``[v]×`` of Eq. (2); ``v`` may be (3,) or (..., 3)."""
    v = np.asarray(v, dtype=float)
    if v.ndim == 1:
        x, y, z = v
        return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def essential(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``E = [t]× R`` (Eq. (1)); ``t`` is normalised to unit length (the manifold of Eq. (4))."""
    R = check_rotation(R)
    t = _unit(np.asarray(t, dtype=float).reshape(3), "t")
    return skew(t) @ R


def check_rotation(R: np.ndarray, *, tol: float = 1e-4) -> np.ndarray:
    """Return ``R`` as a float (3, 3) array, or raise ``ValueError`` if it is not in SO(3)
    to ``tol`` (‖RᵀR − I‖_F). Rotations read from files are often orthonormal to ~1e-6
    only; within ``tol`` R is returned projected onto SO(3) (polar factor)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3), got {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError("R contains NaN or inf")
    if np.linalg.norm(R.T @ R - np.eye(3)) > tol or np.linalg.det(R) < 0:
        raise ValueError("R is not a rotation matrix (RᵀR ≠ I or det R < 0)")
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0.0:
        raise ValueError(f"{name} must be a finite non-zero vector")
    return v / n


def _rows(x: np.ndarray, width: int, name: str) -> np.ndarray:
    """``x`` as an (N, width) array of finite rows, or a ``ValueError`` naming the first bad row."""
    if x.ndim != 2 or x.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {x.shape}")
    bad = ~np.all(np.isfinite(x), axis=1)
    if bad.any():
        raise ValueError(f"{name} row {int(np.flatnonzero(bad)[0])} contains NaN or inf")
    return x


def normalize_bearings(f: np.ndarray, name: str = "f") -> np.ndarray:
    """Validate an (N, 3) array and scale each row to unit norm.

    A zero or non-finite row is a ``ValueError`` naming the row (DESIGN.md, Conventions).
    """
    f = np.asarray(f)
    if f.dtype == object or not np.issubdtype(f.dtype, np.number):
        raise TypeError(f"{name} must be a numeric array, got dtype {f.dtype}")
    f = f.astype(float, copy=False)
    if f.ndim == 2 and f.shape[1] == 3:  # common case: one pass, no overflow or underflow
        sq = np.einsum("ij,ij->i", f, f)
        if np.isfinite(sq).all() and sq.min(initial=1.0) > 1e-280:
            return f / np.sqrt(sq)[:, None]
    f = _rows(f, 3, name)
    norms = np.linalg.norm(f, axis=1)
    zero = norms <= np.finfo(float).tiny
    if zero.any():
        raise ValueError(f"{name} row {int(np.flatnonzero(zero)[0])} is a zero vector")
    return f / norms[:, None]


def bearings(pixels: np.ndarray, K: np.ndarray, name: str = "pixels") -> np.ndarray:
    """Unit bearing vectors ``K⁻¹ [u, v, 1]ᵀ / ‖·‖`` from (N, 2) pixel coordinates (§3)."""
    K = np.asarray(K, dtype=float)
    if K.shape != (3, 3):
        raise ValueError(f"K must have shape (3, 3), got {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ValueError("K contains NaN or inf")
    if abs(np.linalg.det(K)) < 1e-12 * max(1.0, np.abs(K).max()) ** 3:
        raise ValueError("K is singular")
    x = _rows(np.asarray(pixels, dtype=float), 2, name)
    h = np.column_stack([x, np.ones(len(x))])
    return normalize_bearings(np.linalg.solve(K, h.T).T, name)


def rotation_error_deg(R_true: np.ndarray, R_est: np.ndarray) -> float:
    """ε_rot of §7: ``arccos((trace(R_trueᵀ R*) − 1)/2)`` in degrees.

    Evaluated as ``atan2(sin θ, cos θ)`` with sin θ from the skew part of R_trueᵀR*, which
    equals the arccos form but stays accurate for tiny angles (arccos near 1 cannot resolve
    angles below ~1e-6°).
    """
    M = np.asarray(R_true, dtype=float).T @ np.asarray(R_est, dtype=float)
    c = (np.trace(M) - 1.0) / 2.0
    s = 0.5 * np.linalg.norm([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    return float(np.degrees(np.arctan2(s, c)))


def translation_error_deg(t_true: np.ndarray, t_est: np.ndarray) -> float:
    """ε_tran of §7: the angle between translation directions, in degrees.

    A zero ground-truth translation makes the angle undefined; following the footnote of
    §7.2.3 it is reported as 90°.
    """
    a, b = np.asarray(t_true, float).ravel(), np.asarray(t_est, float).ravel()
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0.0 or nb == 0.0:
        return 90.0
    return float(np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)))


def pose_candidates(E: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The four (R, t) with ``[t]× R ∝ ±E``, ``‖t‖ = 1`` (Hartley & Zisserman §9.6.2)."""
    U, _, Vt = np.linalg.svd(np.asarray(E, dtype=float))
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    t = U[:, 2]
    Ra, Rb = U @ _W @ Vt, U @ _W.T @ Vt
    return [(Ra, t), (Ra, -t), (Rb, t), (Rb, -t)]


def triangulate_depths(
    f1: np.ndarray, f2: np.ndarray, R: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Depths ``(d1, d2)`` minimising ``‖d1 f1 − d2 R f2 − t‖`` per point (midpoint method).

    Vectorised closed form of the 2×2 normal equations; parallel rays get depth 0.
    """
    g = f2 @ R.T
    a = np.einsum("ij,ij->i", f1, f1)
    b = np.einsum("ij,ij->i", f1, g)
    c = np.einsum("ij,ij->i", g, g)
    p = f1 @ t
    q = g @ t
    det = a * c - b * b
    ok = det > 1e-12
    d1 = np.where(ok, (c * p - b * q) / np.where(ok, det, 1.0), 0.0)
    d2 = np.where(ok, (b * p - a * q) / np.where(ok, det, 1.0), 0.0)
    return d1, d2


@dataclass(frozen=True)
class Decomposition:
    """The cheirality choice among the four candidates of an E."""

    R: np.ndarray
    t: np.ndarray
    n_in_front: int
    n_points: int
    counts: tuple[int, int, int, int]


def decompose(E: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> Decomposition:
    """Step 6 of Algorithm 1: the candidate with most points in front of both cameras."""
    cands = pose_candidates(E)
    counts = []
    for R, t in cands:
        d1, d2 = triangulate_depths(f1, f2, R, t)
        counts.append(int(np.count_nonzero((d1 > 0) & (d2 > 0))))
    k = int(np.argmax(counts))
    R, t = cands[k]
    return Decomposition(R, t, counts[k], len(f1), tuple(counts))


def pure_rotation_statistic(f1: np.ndarray, f2: np.ndarray, R: np.ndarray) -> float:
    """Mean of ``‖f1ᵢ × R f2ᵢ‖`` over the points (§4.1, §7.2.3; Kneip & Lynen's statistic).

    For unit bearings this is the mean sine of the parallax angle; it is (near) zero under
    (near) pure rotation.
    """
    return float(np.mean(np.linalg.norm(np.cross(f1, f2 @ R.T), axis=1)))


def rotation_from_euler(angles: np.ndarray) -> np.ndarray:
    """``Rz(γ) Ry(β) Rx(α)`` from ``angles = (α, β, γ)`` in radians."""
    a, b, c = np.asarray(angles, dtype=float)
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    Rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula ``exp([w]×)``."""
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w)
    K = skew(w)
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K


def project_to_essential(E: np.ndarray) -> np.ndarray:
    """Nearest point of the normalised essential manifold: singular values (1, 1, 0)."""
    U, _, Vt = np.linalg.svd(np.asarray(E, dtype=float))
    return U @ np.diag([1.0, 1.0, 0.0]) @ Vt


def from_opencv(R_cv: np.ndarray, t_cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convert OpenCV's pose (``X₂ = R_cv X₁ + t_cv``, ``x2ᵀ E_cv x1 = 0``) to ours.

    Ours maps view 2 into view 1 (``X₁ = R X₂ + b t``): ``R = R_cvᵀ``, ``t = −R_cvᵀ t_cv``
    normalised; then ``E = [t]× R ∝ E_cvᵀ``.
    """
    R_cv = check_rotation(R_cv)
    t = -R_cv.T @ np.asarray(t_cv, dtype=float).reshape(3)
    return R_cv.T, _unit(t, "t_cv")


def to_opencv(R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`from_opencv`: ``R_cv = Rᵀ``, ``t_cv = −Rᵀ t``."""
    R = check_rotation(R)
    t = _unit(np.asarray(t, dtype=float).reshape(3), "t")
    return R.T, -R.T @ t
