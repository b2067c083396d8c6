"""Many independent problems at once: ``solve_many`` (the fast path, vectorised).

Every step of the fast path of :func:`npoint.solve` is done for a whole stack of problems
with batched numpy linear algebra — the data matrices C (Eq. (9)), the 8-point start, the
cheirality choice, damped Newton on SO(3) × S², the stationarity multipliers and the
error-bounded certificate of :mod:`npoint.fastcert`. Problems whose batched certificate does
not close are finished one by one by :func:`npoint.solve` (second start, tiny SDP, full SDP),
so the per-problem results are those of ``solve``.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from . import formulations
from .estimate import Estimate
from .fastcert import FastCertificate, error_bounded_verdict
from .geometry import normalize_bearings
from .local import _GENERATORS
from .problem import check_weights, kron_rows
from .solver import PURE_ROTATION_THRESHOLD, solve

_W = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def _skew(v):
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def _exp(w):
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    K = _skew(w)
    safe = np.where(th < 1e-8, 1.0, th)
    a = np.where(th < 1e-8, 1.0, np.sin(safe) / safe)
    b = np.where(th < 1e-8, 0.5, (1 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * K + b * (K @ K)


def _tangent(t):
    a = np.where(np.abs(t[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    b1 = np.cross(t, a)
    b1 /= np.linalg.norm(b1, axis=1, keepdims=True)
    return np.stack([b1, np.cross(t, b1)], axis=2)  # (B, 3, 2)


def _candidates(E):
    U, _, Vt = np.linalg.svd(E)
    U = U * np.sign(np.linalg.det(U))[:, None, None]
    Vt = Vt * np.sign(np.linalg.det(Vt))[:, None, None]
    t = U[:, :, 2]
    Ra, Rb = U @ _W @ Vt, U @ _W.T @ Vt
    return [(Ra, t), (Ra, -t), (Rb, t), (Rb, -t)]


def _in_front(f1, f2, R, t):
    g = f2 @ np.swapaxes(R, 1, 2)
    a = (f1 * f1).sum(2)
    b = (f1 * g).sum(2)
    c = (g * g).sum(2)
    p = (f1 @ t[:, :, None])[:, :, 0]
    q = (g @ t[:, :, None])[:, :, 0]
    det = a * c - b * b
    ok = det > 1e-12
    d1 = np.where(ok, (c * p - b * q) / np.where(ok, det, 1), 0)
    d2 = np.where(ok, (b * p - a * q) / np.where(ok, det, 1), 0)
    return np.count_nonzero((d1 > 0) & (d2 > 0), axis=1)


def _decompose(E, f1, f2):
    cands = _candidates(E)
    counts = np.stack([_in_front(f1, f2, R, t) for R, t in cands], axis=1)
    k = np.argmax(counts, axis=1)
    R = np.stack([c[0] for c in cands], 1)[np.arange(len(E)), k]
    t = np.stack([c[1] for c in cands], 1)[np.arange(len(E)), k]
    return R, t, counts[np.arange(len(E)), k]


def _factor(C):
    w, V = np.linalg.eigh(C)
    return np.sqrt(np.clip(w, 0, None))[..., :, None] * np.swapaxes(V, -1, -2)


def _cost(L, R, t):
    r = np.einsum("bij,bj->bi", L, (_skew(t) @ R).reshape(-1, 9))
    return np.einsum("bi,bi->b", r, r)


def refine_batch(C, R, t, max_iter: int = 60):
    """Batched damped Newton of :func:`npoint.local.refine` (same model and safeguards)."""
    B = len(C)
    L = _factor(C)
    f = _cost(L, R, t)
    mu = np.zeros(B)
    active = np.ones(B, dtype=bool)
    scale = np.trace(C, axis1=1, axis2=2)
    it = np.zeros(B, dtype=int)
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        Ri, ti, Li = R[idx], t[idx], L[idx]
        Bt = _tangent(ti)
        TR = _skew(ti) @ Ri
        Bx = [_skew(Bt[:, :, j]) @ Ri for j in range(2)]
        J = np.stack([(TR @ G).reshape(-1, 9) for G in _GENERATORS]
                     + [M.reshape(-1, 9) for M in Bx], axis=2)
        T = np.zeros((len(idx), 5, 5, 9))
        for a, Ga in enumerate(_GENERATORS):
            for b, Gb in enumerate(_GENERATORS):
                T[:, a, b] = (TR @ (0.5 * (Ga @ Gb + Gb @ Ga))).reshape(-1, 9)
            for j in range(2):
                T[:, a, 3 + j] = T[:, 3 + j, a] = (Bx[j] @ Ga).reshape(-1, 9)
        T[:, 3, 3] = T[:, 4, 4] = -TR.reshape(-1, 9)
        r = np.einsum("bij,bj->bi", Li, TR.reshape(-1, 9))
        LJ = Li @ J
        Ce = np.einsum("bji,bj->bi", Li, r)
        g = 2 * np.einsum("bji,bj->bi", LJ, r)
        H = 2 * np.swapaxes(LJ, 1, 2) @ LJ + 2 * np.einsum("bijk,bk->bij", T, Ce)
        gn = np.linalg.norm(g, axis=1)
        done = gn <= 1e-15
        lmin = np.linalg.eigvalsh(H)[:, 0]
        mi = np.maximum(mu[idx], np.where(lmin < 1e-12 * scale[idx], 1e-12 * scale[idx] - lmin, 0))
        step = np.linalg.solve(H + mi[:, None, None] * np.eye(5), -g[:, :, None])[:, :, 0]
        Rn = Ri @ _exp(step[:, :3])
        tn = ti + np.einsum("bij,bj->bi", Bt, step[:, 3:])
        tn /= np.linalg.norm(tn, axis=1, keepdims=True)
        fn = _cost(Li, Rn, tn)
        acc = (fn <= f[idx]) & ~done
        R[idx[acc]], t[idx[acc]], f[idx[acc]] = Rn[acc], tn[acc], fn[acc]
        mu[idx] = np.where(acc, mi * 0.1, np.maximum(10 * mi, 1e-10 * scale[idx]))
        it[idx] += 1
        tiny = np.linalg.norm(step, axis=1) < 1e-13
        stuck = ~acc & (mi > 1e6 * scale[idx])
        active[idx[done | (acc & tiny) | stuck]] = False
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt, t, it


def _orth_complements(v):
    n = v.shape[1]
    M = np.concatenate([v[:, :, None], np.broadcast_to(np.eye(n), (len(v), n, n))], axis=2)
    Q, _ = np.linalg.qr(M)
    return Q[:, :, 1:n]


def certify_batch(C, scale, R, t, formulation: str = "adjugate",
                  fractions=(0.75, 0.5, 0.25, 0.1, 0.05)):
    """Batched :func:`npoint.fastcert.fast_certificate` using the closed-form multiplier guess
    (no tiny SDP); returns the certificates and a mask of those that closed."""
    form = formulations.get(formulation)
    B, n = len(C), form.n
    if form.name != "adjugate":
        raise ValueError("certify_batch supports the adjugate formulation only")
    x = np.concatenate([(_skew(t) @ R).reshape(B, 9), t, np.einsum("bji,bj->bi", R, t)], axis=1)
    C0 = np.zeros((B, n, n))
    C0[:, :9, :9] = C
    m = form.m
    A_flat = form.A.reshape(m, n * n)
    G = np.swapaxes((x @ form.A.reshape(m * n, n).T).reshape(B, m, n), 1, 2)
    rhs = np.einsum("bij,bj->bi", C0, x)
    U, S, Vt = np.linalg.svd(G, full_matrices=True)
    r = 10  # rank of ∇h at a feasible point of `adjugate` = codimension 15 − 5
    lam0 = np.einsum("bji,bj->bi", Vt[:, :r], np.einsum("bji,bj->bi", U[:, :, :r], rhs) / S[:, :r])
    resid = np.linalg.norm(np.einsum("bik,bk->bi", G, lam0) - rhs, axis=1)
    N = np.swapaxes(Vt[:, r:], 1, 2)
    We, Wa = _orth_complements(x[:, :9]), _orth_complements(x[:, 9:])

    def hess(lam):
        return C0 - (lam @ A_flat).reshape(B, n, n)

    Q0 = hess(lam0)
    m0 = np.linalg.eigvalsh(np.swapaxes(We, 1, 2) @ Q0[:, :9, :9] @ We)[:, 0]
    MN = (np.swapaxes(N, 1, 2) @ A_flat).reshape(B, -1, n, n)
    Ma = np.swapaxes(Wa, 1, 2)[:, None] @ MN[:, :, 9:, 9:] @ Wa[:, None]
    T0 = np.swapaxes(Wa, 1, 2) @ Q0[:, 9:, 9:] @ Wa
    d = Wa.shape[2]
    A = np.swapaxes(Ma.reshape(B, Ma.shape[1], -1), 1, 2)
    Ap = np.linalg.pinv(A)
    best_lam, best_min = lam0, np.full(B, -np.inf)
    for frac in fractions:
        target = (T0 - (frac * m0)[:, None, None] * np.eye(d)).reshape(B, -1)
        s = np.einsum("bij,bj->bi", Ap, target)
        lam = lam0 + np.einsum("bij,bj->bi", N, s)
        Q = hess(lam)
        mn = np.minimum(
            np.linalg.eigvalsh(np.swapaxes(We, 1, 2) @ Q[:, :9, :9] @ We)[:, 0],
            np.linalg.eigvalsh(np.swapaxes(Wa, 1, 2) @ Q[:, 9:, 9:] @ Wa)[:, 0],
        )
        better = mn > best_min
        best_lam = np.where(better[:, None], lam, best_lam)
        best_min = np.where(better, mn, best_min)
    w = np.linalg.eigvalsh(hess(best_lam))
    e = (_skew(t) @ R).reshape(B, 9)
    manifold = np.maximum(np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2)),
                          np.abs(np.linalg.norm(t, axis=1) - 1))
    lower, cost, gap, rel, err, ok = error_bounded_verdict(
        form, w, best_lam, np.linalg.norm(C0, axis=(1, 2)), np.einsum("bi,bij,bj->b", e, C, e),
        np.abs(C).sum(axis=(1, 2)), (e * e).sum(1), manifold)
    ok &= best_min > 0
    certs = [FastCertificate(bool(ok[b]), lower[b] * scale[b], cost[b] * scale[b],
                             gap[b] * scale[b], float(rel[b]), w[b, 0] * scale[b],
                             err[b] * scale[b], float(resid[b]), form.name)
             for b in range(B)]
    return certs, ok


def _solve_group(f1, f2, w, pure_rotation_threshold) -> list[Estimate]:
    """Fast path for a stack of problems with equal N (f1, f2: (B, N, 3))."""
    B, N = f1.shape[:2]
    t0 = time.perf_counter()
    M = kron_rows(f1.reshape(-1, 3), f2.reshape(-1, 3)).reshape(B, N, 9)
    MW = M if w is None else M * w[:, :, None]
    C = np.swapaxes(MW, 1, 2) @ M
    C = 0.5 * (C + np.swapaxes(C, 1, 2))
    scale = np.trace(C, axis1=1, axis2=2)
    Cs = C / scale[:, None, None]
    _, V = np.linalg.eigh(Cs)
    U, _, Vt = np.linalg.svd(V[:, :, 0].reshape(B, 3, 3))
    E8 = U @ np.diag([1.0, 1.0, 0.0]) @ Vt
    R0, t0_, _ = _decompose(E8, f1, f2)
    cost0 = np.einsum("bi,bij,bj->b", (_skew(t0_) @ R0).reshape(B, 9), C,
                      (_skew(t0_) @ R0).reshape(B, 9))
    R, t, its = refine_batch(Cs, R0.copy(), t0_.copy())
    certs, ok = certify_batch(Cs, scale, R, t)
    E = _skew(t) @ R
    R, t, front = _decompose(E, f1, f2)
    E = _skew(t) @ R
    e = E.reshape(B, 9)
    cost = np.einsum("bi,bij,bj->b", e, C, e)
    stats = np.linalg.norm(np.cross(f1, np.einsum("bij,bnj->bni", R, f2)), axis=2).mean(axis=1)
    elapsed = (time.perf_counter() - t0) / B
    out = []
    for b in range(B):
        if not ok[b]:
            out.append(None)
            continue
        stat = float(stats[b])
        out.append(Estimate(
            E=E[b], R=R[b], t=t[b], cost=float(cost[b]), cost_before_polish=float(cost0[b]),
            sdp_value=None, dual_value=None, singular_values_Xe=None, singular_values_Xt=None,
            rank_test=None, pure_rotation=bool(stat < pure_rotation_threshold),
            pure_rotation_statistic=stat, n_points=N, n_in_front=int(front[b]), backend="none",
            formulation="adjugate", polished=True, sdp_status="", sdp_iterations=0,
            timings={"total": elapsed, "batched": True}, local_iterations=int(its[b]),
            method="fast", path="fast-batch", certificate=certs[b].to_dict()))
    return out


def _solve_chunk(args):
    f1s, f2s, ws, prt = args
    return _solve_all(f1s, f2s, ws, prt, progress=False)


def _solve_all(f1s, f2s, ws, prt, progress) -> list[Estimate]:
    n = len(f1s)
    results: list[Estimate | None] = [None] * n
    groups: dict[int, list[int]] = {}
    for i, f in enumerate(f1s):
        groups.setdefault(len(f), []).append(i)
    for idx in groups.values():
        f1 = np.stack([f1s[i] for i in idx])
        f2 = np.stack([f2s[i] for i in idx])
        w = None if ws is None else np.stack([ws[i] for i in idx])
        if w is not None and np.all(w == 1):
            w = None
        for i, est in zip(idx, _solve_group(f1, f2, w, prt), strict=True):
            results[i] = est
    missing = [i for i, r in enumerate(results) if r is None]
    for k, i in enumerate(missing):
        results[i] = solve(f1s[i], f2s[i], None if ws is None else ws[i],
                           pure_rotation_threshold=prt)
        if progress:
            sys.stderr.write(f"\r  fallback {k + 1}/{len(missing)}")
    return results  # type: ignore[return-value]


def solve_many(
    f1s,
    f2s,
    weights=None,
    *,
    workers: int = 1,
    chunk: int = 2000,
    executor=None,
    progress: bool = False,
    pure_rotation_threshold: float = PURE_ROTATION_THRESHOLD,
) -> list[Estimate]:
    """Solve many independent problems; ``solve_many(...)[i]`` matches ``solve(f1s[i], f2s[i])``.

    ``f1s``, ``f2s``: sequences of (Nᵢ, 3) bearing arrays (sizes may differ) or (B, N, 3)
    arrays. ``workers > 1`` splits the batch into chunks of ``chunk`` problems solved in
    worker processes; ``executor`` (anything with ``map``, e.g. ``concurrent.futures``
    executors or a Dask ``Client.get_executor()``) runs the chunks there instead.
    """
    if len(f1s) != len(f2s):
        raise ValueError(f"f1s has {len(f1s)} problems, f2s has {len(f2s)}")
    F1, F2, W = [], [], None if weights is None else []
    for i, (a, b) in enumerate(zip(f1s, f2s, strict=True)):
        a = normalize_bearings(a, f"f1s[{i}]")
        b = normalize_bearings(b, f"f2s[{i}]")
        if a.shape != b.shape:
            raise ValueError(f"problem {i}: f1 and f2 have different shapes")
        n_active = len(a)
        if weights is not None:
            wi = check_weights(weights[i], len(a))
            W.append(wi)
            n_active = int(np.count_nonzero(wi > 0))
        if n_active < 8:
            raise ValueError(f"problem {i}: need at least 8 correspondences, got {n_active}")
        F1.append(a)
        F2.append(b)
    if executor is None and (workers <= 1 or len(F1) <= chunk):
        return _solve_all(F1, F2, W, pure_rotation_threshold, progress)
    parts = [(F1[i:i + chunk], F2[i:i + chunk], None if W is None else W[i:i + chunk],
              pure_rotation_threshold) for i in range(0, len(F1), chunk)]
    if executor is not None:
        return _gather(executor.map(_solve_chunk, parts), len(F1), chunk, progress)
    with ProcessPoolExecutor(max_workers=workers) as ex:
        return _gather(ex.map(_solve_chunk, parts), len(F1), chunk, progress)


def _gather(results, total: int, chunk: int, progress: bool) -> list[Estimate]:
    out: list[Estimate] = []
    for k, res in enumerate(results, 1):
        out.extend(res)
        if progress:
            sys.stderr.write(f"\r  {min(k * chunk, total)}/{total} problems")
    if progress:
        sys.stderr.write("\n")
    return out
