"""Compiled (numba) kernels of the certified fast path, one problem or a whole batch per call.

The same algorithm as the numpy reference modules — :mod:`npoint.problem` (C of Eq. (9)),
:mod:`npoint.local` (8-point start, damped Newton on SO(3) × S²), :mod:`npoint.multipliers`
and :mod:`npoint.fastcert` (stationarity multipliers of the ``adjugate`` relaxation, the search
over their family, the spectrum of Q(λ)) and the cheirality choice of
:func:`npoint.geometry.decompose` — written as loops over 3×3 … 15×15 arrays so that one
problem costs tens of microseconds instead of a thousand numpy calls. The tests compare every
kernel with its numpy reference.

**The canonical frame.** With U = [b₁, b₂, t] and V = Rᵀ[−b₂, b₁, t] (b₁, b₂ an orthonormal
basis of t⊥, both frames right-handed), ``E = [t]×R = U diag(1, 1, 0) Vᵀ``. The constraints of
the ``adjugate`` formulation are invariant under ``E ↦ UᵀEV, t ↦ Uᵀt, q ↦ Vᵀq``, so the QCQP
for C is the QCQP for ``C̃ = (Uᵀ⊗Vᵀ) C (U⊗V)`` at the *fixed* point x̃ = [vec D; e₃; e₃]. The
stationarity matrix G = [Aᵢx̃], its pseudo-inverse, the 13-dimensional multiplier family
λ₀ + N s (rank ∇h = 10 of 23 constraints) and the complements of the known null vectors are
therefore constants, computed once in :func:`constants`. Only C̃ changes per problem.

**The multiplier search** (DESIGN.md "Certificates"): Q(λ) = blkdiag(Q_e, Q_a) (e-block 9×9,
(t, q)-block 6×6). First the closed-form guess of :func:`npoint.multipliers._block_target`
(auxiliary block → α·I by least squares over the family); if that leaves Q indefinite on the
complement of the null vectors, a log-det barrier method maximises the smallest eigenvalue over
the family (``max τ s.t. Q̄(s) ⪰ τI``, 14 variables, Newton steps on the central path) and stops
as soon as Q̄(s) ≻ 0. This replaces the ~5 ms interior-point call (clarabel) of the numpy path.
The lower bound does not depend on the frame being exact: for any orthogonal U, V the
e-projection of the feasible set is the normalised essential manifold, so the canonical QCQP
has the same minimum; only the rounding of C̃ enters, and the verdict bounds it.

numba caches compiled code per source file (``cache=True``) and re-compiles when this file
changes; keeping every kernel in this one file means a cached caller never outlives an edited
callee.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import formulations

_EPS = np.finfo(float).eps
GUESS_FRACTIONS = np.array([0.5, 0.25, 0.75, 0.1, 0.9, 0.05])
"""Fractions f of the e-block margin tried as the target α = f·m of the closed-form guess."""
SEARCH_MAX_NEWTON = 80
"""Newton steps of the barrier search before it gives up (~7 when it succeeds on the paper's
scenes, docs/notes/speed.md)."""

# status codes of the multiplier search (per problem)
GUESS, SEARCH, NOT_FOUND = 0, 1, 2


# ---------------------------------------------------------------------------- small algebra

@njit(cache=True)
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _skew(v):
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2], S[1, 2] = -v[2], v[1], -v[0]
    S[1, 0], S[2, 0], S[2, 1] = v[2], -v[1], v[0]
    return S


@njit(cache=True)
def _so3_exp(w):
    th = np.sqrt(_dot(w, w))
    K = _skew(w)
    K2 = _mm(K, K)
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K2
    return np.eye(3) + (np.sin(th) / th) * K + ((1.0 - np.cos(th)) / th ** 2) * K2


@njit(cache=True)
def _tangent_basis(t):
    """b₁, b₂ with [b₁, b₂, t] a right-handed orthonormal frame (as in :mod:`npoint.local`)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(t[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = _cross(t, a)
    b1 /= np.sqrt(_dot(b1, b1))
    return b1, _cross(t, b1)


@njit(cache=True)
def _mm(A, B):
    """A @ B by loops: for the 3×3 … 9×9 products here BLAS call overhead dominates."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for p in range(k):
            a = A[i, p]
            for j in range(m):
                out[i, j] += a * B[p, j]
    return out


@njit(cache=True)
def _dot(a, b):
    s = 0.0
    for i in range(len(a)):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _mv(A, x):
    n, k = A.shape
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for p in range(k):
            s += A[i, p] * x[p]
        out[i] = s
    return out


@njit(cache=True)
def _cholesky(S, L):
    """L Lᵀ = S in place of L; False when S is not (numerically) positive definite."""
    n = S.shape[0]
    for j in range(n):
        d = S[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            s = S[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True)
def _chol_solve(L, b):
    """x with L Lᵀ x = b."""
    n = L.shape[0]
    y = np.empty(n)
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def _whiten(L, M):
    """L⁻¹ M L⁻ᵀ for lower-triangular L (two triangular solves)."""
    n = L.shape[0]
    X = np.empty((n, n))
    for c in range(n):  # X = L⁻¹ M (column by column)
        for i in range(n):
            s = M[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
    Y = np.empty((n, n))
    for r in range(n):  # Y = X L⁻ᵀ, i.e. L Yᵀ = Xᵀ
        for i in range(n):
            s = X[r, i]
            for k in range(i):
                s -= L[i, k] * Y[r, k]
            Y[r, i] = s / L[i, i]
    return Y


# ----------------------------------------------------------------- data matrix and 8-point

@njit(cache=True)
def data_matrix(f1, f2, w):
    """``C = Σ wᵢ (f1ᵢ ⊗ f2ᵢ)(f1ᵢ ⊗ f2ᵢ)ᵀ`` (Eq. (9)/(13), row-major vec)."""
    C = np.zeros((9, 9))
    k = np.empty(9)
    for i in range(f1.shape[0]):
        for a in range(3):
            for b in range(3):
                k[3 * a + b] = f1[i, a] * f2[i, b]
        wi = w[i]
        for p in range(9):
            kp = wi * k[p]
            for q in range(p, 9):
                C[p, q] += kp * k[q]
    for p in range(9):
        for q in range(p):
            C[p, q] = C[q, p]
    return C


_W90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


@njit(cache=True)
def _first_candidate(E):
    """The first of the four (R, t) of :func:`npoint.geometry.pose_candidates`."""
    U, _, Vt = np.linalg.svd(E)
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    return _mm(_mm(U, _W90), Vt), U[:, 2].copy()


@njit(cache=True)
def eight_point_start(VC):
    """(R, t) of the smallest eigenvector of C (``VC``: its eigenvectors, ascending), Hartley."""
    return _first_candidate(np.ascontiguousarray(VC[:, 0]).reshape(3, 3))


# -------------------------------------------------------------------- damped Newton (local)

_GEN = np.zeros((3, 3, 3))
_GEN[0, 2, 1], _GEN[0, 1, 2] = 1.0, -1.0
_GEN[1, 0, 2], _GEN[1, 2, 0] = 1.0, -1.0
_GEN[2, 1, 0], _GEN[2, 0, 1] = 1.0, -1.0


@njit(cache=True)
def _cost(L, R, t):
    r = _mv(L, _mm(_skew(t), R).ravel())
    return _dot(r, r)


@njit(cache=True)
def refine(L, R, t, max_iter, grad_tol, max_retries):
    """Damped Newton on SO(3) × S² (the algorithm of :func:`npoint.local.refine`).

    ``L`` is the factor with LᵀL = C. Returns (R, t, cost, iterations, ‖grad‖, converged,
    initial cost).
    """
    t = t / np.sqrt(_dot(t, t))
    C = _mm(L.T, L)
    f = f0 = _cost(L, R, t)
    scale = max(np.trace(C), 1e-300)
    mu = 0.0
    g_norm = np.inf
    it = 0
    converged = False
    J = np.empty((9, 5))
    T = np.zeros((5, 5, 9))
    LH = np.zeros((5, 5))
    sym = np.empty((3, 3, 3, 3))
    for a in range(3):
        for b in range(3):
            sym[a, b] = 0.5 * (_mm(_GEN[a], _GEN[b]) + _mm(_GEN[b], _GEN[a]))
    while it < max_iter:
        it += 1
        b1, b2 = _tangent_basis(t)
        TR = _mm(_skew(t), R)
        Bx1, Bx2 = _mm(_skew(b1), R), _mm(_skew(b2), R)
        for a in range(3):
            J[:, a] = _mm(TR, _GEN[a]).ravel()
        J[:, 3], J[:, 4] = Bx1.ravel(), Bx2.ravel()
        for a in range(3):
            for b in range(3):
                T[a, b] = _mm(TR, sym[a, b]).ravel()
            c1, c2 = _mm(Bx1, _GEN[a]).ravel(), _mm(Bx2, _GEN[a]).ravel()
            T[3, a], T[a, 3], T[4, a], T[a, 4] = c1, c1, c2, c2
        T[3, 3] = -TR.ravel()
        T[4, 4] = -TR.ravel()
        T[3, 4] = 0.0
        T[4, 3] = 0.0
        r = _mv(L, TR.ravel())
        LJ = _mm(L, J)
        Ce = _mv(L.T, r)
        g = 2.0 * _mv(LJ.T, r)
        H = 2.0 * _mm(LJ.T, LJ)
        for a in range(5):
            for b in range(5):
                H[a, b] += 2.0 * _dot(T[a, b], Ce)
        g_norm = np.sqrt(_dot(g, g))
        if g_norm <= grad_tol:
            converged = True
            break
        # indefinite H: μ ≥ 1e-12·scale − 2λ_min(H) as in npoint.local (eigenvalues only
        # when the cheap Cholesky test fails)
        if not _cholesky(H - 1e-12 * scale * np.eye(5), LH):
            lam_min = np.linalg.eigvalsh(H)[0]
            if lam_min < 1e-12 * scale:
                mu = max(mu, 1e-12 * scale - 2.0 * lam_min)
        improved = False
        step = np.zeros(5)
        R_new, t_new, f_new = R, t, f
        for _ in range(max_retries):
            Hm = H + mu * np.eye(5)
            if _cholesky(Hm, LH):
                step = _chol_solve(LH, -g)
            else:  # H + μI is PD by the choice of μ up to rounding
                step = np.linalg.solve(Hm, -g)
            R_new = _mm(R, _so3_exp(step[:3].copy()))
            t_new = t + step[3] * b1 + step[4] * b2
            t_new = t_new / np.sqrt(_dot(t_new, t_new))
            f_new = _cost(L, R_new, t_new)
            small = np.sqrt(_dot(step, step)) < 1e-6
            noise_ok = mu == 0.0 and small and f_new <= f * (1.0 + 64.0 * _EPS)
            if f_new <= f or noise_ok:
                improved = True
                break
            mu = max(10.0 * mu, 1e-10 * scale)
        if not improved:
            converged = True
            break
        R, t, f = R_new, t_new, f_new
        mu *= 0.1
        if np.sqrt(_dot(step, step)) < 1e-13:
            converged = True
            break
    U, _, Vt = np.linalg.svd(R)
    R = _mm(U, Vt)
    return R, t, _cost(L, R, t), it, g_norm, converged, f0


@njit(cache=True)
def factor(C):
    """L with LᵀL = C (:func:`npoint.local._factor`)."""
    wC, VC = np.linalg.eigh(C)
    return np.sqrt(np.maximum(wC, 0.0)).reshape(9, 1) * VC.T


@njit(cache=True)
def refine_C(C, R, t, max_iter, grad_tol, max_retries):
    """:func:`refine` from C itself."""
    return refine(factor(C), R, t, max_iter, grad_tol, max_retries)


@njit(cache=True)
def gnc_step(MM, M, w, R, t, max_iter, max_retries):
    """One warm-started inner solve of Algorithm 2: C(w) = Σ wᵢ mᵢmᵢᵀ from the upper
    triangles ``MM`` (N × 45) of the outer products of the rows of ``M`` (N × 9), damped
    Newton on C(w)/trace from (R, t), and the residuals ``M e`` at the new pose. Returns
    (R, t, residuals, ok); ok is False when every weight is zero."""
    c = w @ MM
    C = np.empty((9, 9))
    k = 0
    for p in range(9):
        for q in range(p, 9):
            C[p, q] = C[q, p] = c[k]
            k += 1
    tr = np.trace(C)
    if not tr > 0.0:
        return R, t, np.zeros(M.shape[0]), False
    R1, t1, _, _, _, _, _ = refine(factor(C / tr), R, t, max_iter, 1e-15, max_retries)
    return R1, t1, M @ _mm(_skew(t1), R1).ravel(), True


# ------------------------------------------------------------------ certificate (adjugate)

def constants() -> tuple:
    """The canonical-frame constants of the ``adjugate`` certificate (module docstring)."""
    form = formulations.get("adjugate")
    A = form.A
    x = np.concatenate([np.diag([1.0, 1.0, 0.0]).ravel(), [0, 0, 1.0], [0, 0, 1.0]])
    G = np.einsum("kij,j->ik", A, x)
    U, S, Vt = np.linalg.svd(G)
    r = int(np.count_nonzero(S > 1e-10 * S[0]))
    P = Vt[:r].T @ np.diag(1.0 / S[:r]) @ U[:, :r].T
    N = Vt[r:].T
    We = _complement(x[:9])
    Wa = _complement(x[9:])
    Ae = np.ascontiguousarray(A[:, :9, :9].reshape(form.m, 81))
    Aa = np.ascontiguousarray(A[:, 9:, 9:].reshape(form.m, 36))
    Me = np.einsum("ia,kij,jb,kl->lab", We, A[:, :9, :9], We, N)
    Ma = np.einsum("ia,kij,jb,kl->lab", Wa, A[:, 9:, 9:], Wa, N)
    # directions of the family that act only on the null vectors project to 0: drop them
    Svec = np.column_stack([Me.reshape(len(Me), -1), Ma.reshape(len(Ma), -1)])
    _, sv, Zt = np.linalg.svd(Svec.T, full_matrices=False)
    Z = Zt[sv > 1e-12 * sv[0]].T
    Me = np.ascontiguousarray(np.einsum("lab,lj->jab", Me, Z))
    Ma = np.ascontiguousarray(np.einsum("lab,lj->jab", Ma, Z))
    Ap = np.linalg.pinv(Ma.reshape(len(Ma), 25).T)
    return (np.ascontiguousarray(P[:, :9]), np.ascontiguousarray(N @ Z), Ae, Aa, We, Wa, Me, Ma,
            np.ascontiguousarray(Ap), form.A_norms.copy(), form.b.astype(float))


def _complement(v: np.ndarray) -> np.ndarray:
    n = len(v)
    Q, _ = np.linalg.qr(np.column_stack([v, np.eye(n)]))
    return np.ascontiguousarray(Q[:, 1:n])


@njit(cache=True)
def canonical_frame(C, R, t):
    """C̃ = (Uᵀ⊗Vᵀ) C (U⊗V) and the orthogonality defect of U ⊗ V (module docstring)."""
    t = t / np.sqrt(_dot(t, t))
    b1, b2 = _tangent_basis(t)
    U = np.empty((3, 3))
    U[:, 0], U[:, 1], U[:, 2] = b1, b2, t
    V = _mm(R.T, np.column_stack((-b2, b1, t)))
    K = np.empty((9, 9))  # K = Uᵀ ⊗ Vᵀ
    for a in range(3):
        for b in range(3):
            for i in range(3):
                for j in range(3):
                    K[3 * a + b, 3 * i + j] = U[i, a] * V[j, b]
    Ct = _mm(_mm(K, C), K.T)
    Ct = 0.5 * (Ct + Ct.T)
    dU = _mm(U.T, U) - np.eye(3)
    dV = _mm(V.T, V) - np.eye(3)
    defect = max(np.sqrt((dU * dU).sum()), np.sqrt((dV * dV).sum()))
    return Ct, defect


@njit(cache=True)
def _blocks(Ct, lam, Ae, Aa):
    Qe = Ct - _mv(Ae.T, lam).reshape(9, 9)
    Qa = -_mv(Aa.T, lam).reshape(6, 6)
    return Qe, Qa


@njit(cache=True)
def _reduced(Ae0, Aa0, Me, Ma, s):
    Se = Ae0.copy()
    Sa = Aa0.copy()
    for j in range(len(s)):
        sj = s[j]
        for a in range(Se.shape[0]):
            for b in range(Se.shape[1]):
                Se[a, b] -= sj * Me[j, a, b]
        for a in range(Sa.shape[0]):
            for b in range(Sa.shape[1]):
                Sa[a, b] -= sj * Ma[j, a, b]
    return Se, Sa


@njit(cache=True)
def _barrier_search(Ae0, Aa0, Me, Ma, s0, max_newton):
    """max τ over s s.t. Āe(s) ⪰ τI, Āa(s) ⪰ τI by a log-det barrier; stops as soon as
    Ā(s) ≻ 0 (so the returned τ is only a lower bound, ≥ 0, of λ_min(Ā(s))).

    ``Ā(s) = Ā₀ − Σ sⱼ M̄ⱼ`` (reduced blocks). Minimises ``−τ/μ − log det(Āe − τI)
    − log det(Āa − τI)`` by Newton steps with a feasibility-keeping backtracking line search,
    dividing μ by 10 when the Newton decrement is small. Returns (s, τ, Newton steps).
    """
    k = len(s0)
    ne, na = Ae0.shape[0], Aa0.shape[0]
    nv = ne + na
    s = s0.copy()
    Se, Sa = _reduced(Ae0, Aa0, Me, Ma, s)
    lmin = min(np.linalg.eigvalsh(Se)[0], np.linalg.eigvalsh(Sa)[0])
    scale = max(np.abs(Se).max(), np.abs(Sa).max())
    delta = max(abs(lmin), 1e-6 * scale)
    tau = lmin - delta
    mu = delta / nv
    Le = np.zeros((ne, ne))
    La = np.zeros((na, na))
    Ie, Ia = np.eye(ne), np.eye(na)
    z = np.empty(k + 1)
    Ye = np.empty((k + 1, ne, ne))
    Ya = np.empty((k + 1, na, na))
    for it in range(max_newton):
        # τ lags λ_min(Ā(s)) on the central path: test Ā(s) ≻ 0 itself (two Cholesky)
        if tau > 0.0 or (_cholesky(Se, Le) and _cholesky(Sa, La)):
            return s, max(tau, 0.0), it
        _cholesky(Se - tau * Ie, Le)
        _cholesky(Sa - tau * Ia, La)
        for j in range(k):
            Ye[j] = _whiten(Le, Me[j])
            Ya[j] = _whiten(La, Ma[j])
        Ye[k] = _whiten(Le, Ie)
        Ya[k] = _whiten(La, Ia)
        grad = np.empty(k + 1)
        H = np.empty((k + 1, k + 1))
        for i in range(k + 1):
            grad[i] = np.trace(Ye[i]) + np.trace(Ya[i])
            for j in range(i + 1):
                H[i, j] = (Ye[i] * Ye[j]).sum() + (Ya[i] * Ya[j]).sum()
                H[j, i] = H[i, j]
        grad[k] -= 1.0 / mu
        dz = np.linalg.solve(H, -grad)
        dec2 = -_dot(grad, dz)
        # backtracking: stay strictly feasible and decrease the barrier objective
        f0 = -tau / mu - 2.0 * (np.log(np.diag(Le)).sum() + np.log(np.diag(La)).sum())
        alpha = 1.0
        accepted = False
        for _ in range(30):
            for j in range(k):
                z[j] = s[j] + alpha * dz[j]
            z[k] = tau + alpha * dz[k]
            Se1, Sa1 = _reduced(Ae0, Aa0, Me, Ma, z[:k])
            if _cholesky(Se1 - z[k] * Ie, Le) and _cholesky(Sa1 - z[k] * Ia, La):
                f1 = -z[k] / mu - 2.0 * (np.log(np.diag(Le)).sum() + np.log(np.diag(La)).sum())
                if f1 <= f0 - 0.25 * alpha * dec2:
                    accepted = True
                    break
            alpha *= 0.5
        if accepted:
            s = z[:k].copy()
            tau = z[k]
            Se, Sa = Se1, Sa1
        if not accepted or dec2 < 1.0:
            mu /= 10.0
            if mu < 1e-18 * scale:
                break
    return s, tau, max_newton


@njit(cache=True)
def multipliers(Ct, P9, NZ, Ae, Aa, We, Wa, Me, Ma, Ap, fractions, max_newton):
    """Multipliers λ (23) in the canonical frame, the spectrum of Q̃(λ) (15, ascending), the
    smallest eigenvalue on the complement of the null vectors, the stationarity residual,
    the search status and its Newton steps (module docstring)."""
    g = Ct[:, 0] + Ct[:, 4]  # C̃ x̃ restricted to e
    lam0 = _mv(P9, g)
    Qe0, Qa0 = _blocks(Ct, lam0, Ae, Aa)
    Ae0 = _mm(_mm(We.T, Qe0), We)
    Aa0 = _mm(_mm(Wa.T, Qa0), Wa)
    k = NZ.shape[1]
    m0 = np.linalg.eigvalsh(Ae0)[0]
    best_s = np.zeros(k)
    best = -np.inf
    status, steps = GUESS, 0
    Le, La = np.zeros((8, 8)), np.zeros((5, 5))
    if m0 > 0.0:
        for f in fractions:
            target = Aa0 - f * m0 * np.eye(5)
            s = _mv(Ap, target.ravel())
            Se, Sa = _reduced(Ae0, Aa0, Me, Ma, s)
            if _cholesky(Se, Le) and _cholesky(Sa, La):  # Q ≻ 0 on the complement
                best, best_s = 0.0, s
                break
            mn = min(np.linalg.eigvalsh(Se)[0], np.linalg.eigvalsh(Sa)[0])
            if mn > best:
                best, best_s = mn, s
    if best == -np.inf:
        best = min(m0, np.linalg.eigvalsh(Aa0)[0])
    if not best >= 0.0:
        s, tau, steps = _barrier_search(Ae0, Aa0, Me, Ma, best_s, max_newton)
        Se, Sa = _reduced(Ae0, Aa0, Me, Ma, s)
        mn = min(np.linalg.eigvalsh(Se)[0], np.linalg.eigvalsh(Sa)[0])
        if mn > best:
            best, best_s = mn, s
        status = SEARCH if best > 0.0 else NOT_FOUND
    lam = lam0 + _mv(NZ, best_s)
    Qe, Qa = _blocks(Ct, lam, Ae, Aa)
    w = np.sort(np.concatenate((np.linalg.eigvalsh(Qe), np.linalg.eigvalsh(Qa))))
    r = np.zeros(15)
    r[:9] = Qe[:, 0] + Qe[:, 4]
    r[9:] = Qa[:, 2] + Qa[:, 5]
    return lam, w, best, np.sqrt(_dot(r, r)), status, steps


# --------------------------------------------------------------------------- cheirality

@njit(cache=True)
def _count_in_front(f1, f2, R, t):
    """Points with positive midpoint depths in both views (:func:`triangulate_depths`)."""
    n = 0
    for i in range(f1.shape[0]):
        x0, x1, x2 = f1[i, 0], f1[i, 1], f1[i, 2]
        y0, y1, y2 = f2[i, 0], f2[i, 1], f2[i, 2]
        g0 = R[0, 0] * y0 + R[0, 1] * y1 + R[0, 2] * y2
        g1 = R[1, 0] * y0 + R[1, 1] * y1 + R[1, 2] * y2
        g2 = R[2, 0] * y0 + R[2, 1] * y1 + R[2, 2] * y2
        a = x0 * x0 + x1 * x1 + x2 * x2
        b = x0 * g0 + x1 * g1 + x2 * g2
        c = g0 * g0 + g1 * g1 + g2 * g2
        p = x0 * t[0] + x1 * t[1] + x2 * t[2]
        q = g0 * t[0] + g1 * t[1] + g2 * t[2]
        det = a * c - b * b
        if det > 1e-12 and (c * p - b * q) / det > 0.0 and (b * p - a * q) / det > 0.0:
            n += 1
    return n


@njit(cache=True)
def decompose(E, f1, f2):
    """The candidate (R, t) of E with most points in front (:func:`npoint.geometry.decompose`)."""
    U, _, Vt = np.linalg.svd(E)
    if np.linalg.det(U) < 0:
        U = -U
    if np.linalg.det(Vt) < 0:
        Vt = -Vt
    t = U[:, 2].copy()
    best_n, best_R, best_t = -1, np.eye(3), t
    for k in range(2):
        Rc = _mm(_mm(U, _W90 if k == 0 else _W90.T.copy()), Vt)
        for sgn in (1.0, -1.0):
            n = _count_in_front(f1, f2, Rc, sgn * t)
            if n > best_n:
                best_n, best_R, best_t = n, Rc, sgn * t
    return best_R, best_t, best_n


@njit(cache=True)
def pure_rotation_statistic(f1, f2, R):
    """Mean of ‖f1ᵢ × R f2ᵢ‖ (§4.1; :func:`npoint.geometry.pure_rotation_statistic`)."""
    s = 0.0
    for i in range(f1.shape[0]):
        y0, y1, y2 = f2[i, 0], f2[i, 1], f2[i, 2]
        g0 = R[0, 0] * y0 + R[0, 1] * y1 + R[0, 2] * y2
        g1 = R[1, 0] * y0 + R[1, 1] * y1 + R[1, 2] * y2
        g2 = R[2, 0] * y0 + R[2, 1] * y1 + R[2, 2] * y2
        c0 = f1[i, 1] * g2 - f1[i, 2] * g1
        c1 = f1[i, 2] * g0 - f1[i, 0] * g2
        c2 = f1[i, 0] * g1 - f1[i, 1] * g0
        s += np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    return s / f1.shape[0]


# ------------------------------------------------------------------------------ verdict

TOL_REL, TOL_ABS = 1e-6, 1e-12


@njit(cache=True)
def verdict(w, lam, A_norms, b, feasible_norm2, C0_norm, cost, C_abs_sum, ee, manifold,
            extra_error, tol_rel, tol_abs):
    """:func:`npoint.fastcert.error_bounded_verdict` for one problem (the same bounds; a test
    checks that the two agree). Returns (lower, gap, rel, error bound, certified)."""
    m, n = len(lam), len(w)
    err = (m + 2) * _EPS * (C0_norm + _dot(np.abs(lam), A_norms)) + extra_error
    err += 4 * n * _EPS * max(abs(w[0]), abs(w[-1]))
    delta = max(0.0, err - w[0])
    bt = _dot(lam, b)
    lower = bt - abs(bt) * m * _EPS - feasible_norm2 * delta
    upper = cost + 40 * _EPS * C_abs_sum * max(1.0, ee) + 20 * manifold
    gap = upper - lower
    rel = gap / upper if upper > 0 else np.inf
    ok = (gap <= tol_abs or rel <= tol_rel) and manifold < 1e-10
    return lower, gap, rel, err, ok


# ------------------------------------------------------------------------------ pipeline

NONFINITE, ZERO = 1, 2


@njit(cache=True)
def unit_rows(f):
    """Rows of f scaled to unit norm (overflow- and underflow-safe), and (first bad row,
    NONFINITE | ZERO) or (−1, 0) (:func:`npoint.geometry.normalize_bearings`)."""
    n = f.shape[0]
    out = np.empty((n, 3))
    tiny = np.finfo(np.float64).tiny
    for i in range(n):
        a0, a1, a2 = abs(f[i, 0]), abs(f[i, 1]), abs(f[i, 2])
        if not (a0 < np.inf and a1 < np.inf and a2 < np.inf):
            return out, i, NONFINITE
        m = max(a0, a1, a2)
        nrm = m * np.sqrt((a0 / m) ** 2 + (a1 / m) ** 2 + (a2 / m) ** 2) if m > 0 else 0.0
        if nrm <= tiny:
            return out, i, ZERO
        for c in range(3):
            out[i, c] = f[i, c] / nrm
    return out, -1, 0

N_SCALARS = 24
(S_SCALE, S_COST, S_COST0, S_ITER, S_GRAD, S_CONV, S_MARGIN, S_RESID, S_STATUS, S_STEPS,
 S_FRAME, S_MANIFOLD, S_CNORM, S_CABS, S_EE, S_FRONT, S_PUREROT, S_LOWER, S_GAP, S_REL,
 S_ERR, S_OK, S_BAD, S_BADKIND) = range(N_SCALARS)


@njit(cache=True)
def solve_one(b, f1, f2, w, offsets, R0s, t0s, has_init, P9, NZ, Ae, Aa, We, Wa, Me, Ma, Ap,
              A_norms, b_vec, fractions, max_newton, out_R, out_t, out_lam, out_w, out_s):
    """The fast path for problem b, rows ``offsets[b]:offsets[b+1]`` of f1, f2, w: unit
    rows (a non-finite or zero row sets ``S_BAD``/``S_BADKIND`` and stops), C (Eq. (9)), the
    8-point start (or ``R0s[b], t0s[b]`` where ``has_init[b]``), damped Newton, the
    canonical-frame multipliers and spectrum, the cheirality choice. Writes the pose, λ, the
    spectrum and the scalars ``out_s[b, S_*]`` (costs of C/scale except S_COST0)
    with the verdict of :func:`verdict`, including the error of the change of frame:
    C̃ = K C Kᵀ with K = Uᵀ⊗Vᵀ orthogonal up to the measured defect d is within
    (6d + 200u)·‖C‖_F of an exactly orthogonal transform of C (the two 9×9 products and the
    polar factor of K)."""
    lo, hi = offsets[b], offsets[b + 1]
    o = out_s[b]
    g1, bad1, kind1 = unit_rows(f1[lo:hi])
    g2, bad2, kind2 = unit_rows(f2[lo:hi])
    o[S_BAD], o[S_BADKIND] = -1, 0
    if bad1 >= 0 or bad2 >= 0:  # the caller raises the ValueError naming the row
        o[S_OK] = 0
        o[S_BAD], o[S_BADKIND] = (bad1, kind1) if bad1 >= 0 else (bad2, 2 + kind2)
        return
    C = data_matrix(g1, g2, w[lo:hi])
    scale = np.trace(C)
    Cs = C / scale
    wC, VC = np.linalg.eigh(Cs)
    L = np.sqrt(np.maximum(wC, 0.0)).reshape(9, 1) * VC.T
    if has_init[b]:
        R0, t0 = R0s[b].copy(), t0s[b] / np.sqrt(_dot(t0s[b], t0s[b]))
    else:
        R0, t0 = eight_point_start(VC)
    e0 = _mm(_skew(t0), R0).ravel()
    R, t, _, it, gn, conv, _ = refine(L, R0, t0, 100, 1e-15, 40)
    Ct, frame = canonical_frame(Cs, R, t)
    lam, wq, mn, resid, status, steps = multipliers(Ct, P9, NZ, Ae, Aa, We, Wa, Me, Ma, Ap,
                                                    fractions, max_newton)
    E = _mm(_skew(t), R)
    e = E.ravel()
    dR = _mm(R.T, R) - np.eye(3)
    Rf, tf, n_front = decompose(E, g1, g2)
    out_R[b], out_t[b], out_lam[b], out_w[b] = Rf, tf, lam, wq
    o[S_SCALE], o[S_COST], o[S_COST0] = scale, _dot(e, _mv(Cs, e)), _dot(e0, _mv(C, e0))
    o[S_ITER], o[S_GRAD], o[S_CONV] = it, gn, conv
    o[S_MARGIN], o[S_RESID], o[S_STATUS], o[S_STEPS] = mn, resid, status, steps
    o[S_FRAME] = frame
    o[S_MANIFOLD] = max(np.abs(dR).max(), abs(np.sqrt(_dot(t, t)) - 1.0))
    o[S_CNORM], o[S_CABS], o[S_EE] = np.sqrt((Cs * Cs).sum()), np.abs(Cs).sum(), _dot(e, e)
    o[S_FRONT], o[S_PUREROT] = n_front, pure_rotation_statistic(g1, g2, Rf)
    lower, gap, rel, err, ok = verdict(
        wq, lam, A_norms, b_vec, 4.0, o[S_CNORM], o[S_COST], o[S_CABS], o[S_EE],
        o[S_MANIFOLD], (6.0 * frame + 200.0 * _EPS) * o[S_CNORM], TOL_REL, TOL_ABS)
    o[S_LOWER], o[S_GAP], o[S_REL], o[S_ERR], o[S_OK] = lower, gap, rel, err, ok


@njit(cache=True)
def solve_batch(*args):
    """:func:`solve_one` for every problem, in order."""
    for b in range(len(args[3]) - 1):
        solve_one(b, *args)


@njit(cache=True, parallel=True)
def solve_batch_parallel(*args):
    """:func:`solve_one` for every problem on numba's threads (problems are independent)."""
    for b in prange(len(args[3]) - 1):
        solve_one(b, *args)
