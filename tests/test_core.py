"""The compiled core (npoint._core) against its numpy oracles (tests/reference), exact
arithmetic and ground truth; its build, threads and GIL."""

import shutil
import subprocess
import sys
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from reference import geometry as refgeo
from reference.local import eight_point, refine

import npoint
from npoint import _core, core, formulations
from npoint.geometry import rotation_error_deg as rot_err
from npoint.geometry import skew
from npoint.problem import Problem
from npoint.verify import exact as ex

ROOT = Path(__file__).resolve().parents[1]


def _scene(seed, fov=360.0, n=100, noise=0.5):
    sc = npoint.make_scene(n, noise, seed=seed, fov_deg=fov)
    return sc, Problem.from_bearings(sc.f1, sc.f2)


def _exact_C(f1, f2, w=None):
    return ex.exact_data_matrix(f1, f2, w)


@pytest.mark.parametrize("weighted", [False, True])
def test_data_matrix_error_is_within_its_bound(weighted):
    """|Ĉ − C| ≤ g·sqrt(Ĉ_pp Ĉ_qq) entrywise against C in exact rationals (docs/notes/rigour.md
    §2); the numpy reference agrees to rounding."""
    sc, p = _scene(0, n=300)
    w = np.random.default_rng(1).uniform(0, 2, 300) if weighted else None
    C, W, nb = core.data_matrix(p.f1, p.f2, w)
    Cx = _exact_C(p.f1, p.f2, w)
    err = np.array([[abs(Fraction(C[i, j]) - Cx[i, j]) for j in range(9)] for i in range(9)],
                   dtype=float)
    assert np.sqrt((err**2).sum()) <= nb
    d = np.sqrt(np.diag(C))
    ref = refgeo.data_matrix(p.f1, p.f2, w)
    assert np.abs(C - ref).max() <= 1e-14 * np.abs(C).max()
    assert W == pytest.approx(300 if w is None else w.sum(), rel=1e-14)
    assert (err <= 1e-14 * np.outer(d, d) + 1e-300).all()


def test_data_matrix_of_a_million_duplicated_rows_stays_within_its_bound():
    """The issue's regime: many duplicated rows. Exact C = k · C(20 rows)."""
    sc, p = _scene(3, n=20)
    k = 50_000
    f1, f2 = np.tile(p.f1, (k, 1)), np.tile(p.f2, (k, 1))
    C, _, nb = core.data_matrix(f1, f2)
    Cx = _exact_C(p.f1, p.f2) * k
    err = np.array([[float(abs(Fraction(C[i, j]) - Cx[i, j])) for j in range(9)]
                    for i in range(9)])
    assert np.sqrt((err**2).sum()) <= nb
    assert nb < 1e-13 * np.trace(C)  # pairwise summation: ~(35 + log₂ N)·u, not N·u


def test_row_normalisation_is_idempotent_and_overflow_safe():
    """The one normalisation of the package: rows of any magnitude become unit rows (to
    rounding), and normalising those again changes no bit (so a certificate's data survive
    being saved, loaded and normalised again)."""
    rng = np.random.default_rng(0)
    f = rng.normal(size=(20_000, 3)) * 10.0 ** rng.uniform(-300, 300, (20_000, 1))
    g = core.unit_rows(f)
    assert np.array_equal(core.unit_rows(g), g)
    assert np.abs((g * g).sum(axis=1) - 1).max() <= 32 * 2.0**-53
    s = f / np.abs(f).max(axis=1, keepdims=True)  # exact-enough rescaling for numpy's norm
    ref = s / np.linalg.norm(s, axis=1, keepdims=True)
    assert np.abs(g - ref).max() < 1e-15
    with pytest.raises(ValueError, match="row 1 is a zero vector"):
        core.unit_rows(np.array([[1.0, 0, 0], [0.0, 0, 0]]))
    with pytest.raises(ValueError, match="row 0 contains NaN"):
        core.unit_rows(np.array([[np.nan, 0, 0]]))


@pytest.mark.parametrize("seed", range(6))
def test_newton_matches_the_numpy_reference(seed):
    sc, p = _scene(seed, fov=60.0 if seed % 2 else 360.0)
    R0, t0 = refgeo.pose_candidates(eight_point(p.C_scaled))[0]
    ref = refine(p.C_scaled, R0, t0)
    got = core.refine(p.C_scaled, R0, t0)
    assert got.converged and got.gradient_norm < 1e-12 and ref.gradient_norm < 1e-12
    assert got.cost == pytest.approx(ref.cost, rel=1e-10)
    assert rot_err(ref.R, got.R) < 1e-7
    assert got.initial_cost == pytest.approx(ref.initial_cost, rel=1e-12)


@pytest.mark.parametrize("seed,fov,noise", [(0, 360.0, 0.5), (1, 60.0, 0.5), (2, 360.0, 0.0),
                                             (3, 45.0, 2.0),
                                             (3, 60.0, 2.0)])
def test_start_factor_matches_the_eigendecomposition(seed, fov, noise):
    """The 8-point start and Newton's factor without the eigendecomposition (newton.hpp):
    v0 is numpy's eigenvector of the smallest eigenvalue of C, and LᵀL = C + offset·I to
    rounding, also for the rank-8 C of noise-free data."""
    sc, p = _scene(seed, fov=fov, noise=noise)
    C = p.C_scaled
    L, offset, v0 = _core.start_factor(C)
    vals, vecs = np.linalg.eigh(C)
    # the iteration settles unless the two smallest eigenvalues are within ~½ of each other
    iterated = vals[0] / vals[1] < 0.3
    assert (0 < offset <= 2.0**-43 * np.trace(C) * (1 + 1e-15)) if iterated else offset >= 0
    assert min(np.abs(v0 - vecs[:, 0]).max(), np.abs(v0 + vecs[:, 0]).max()) < 1e-9
    assert np.abs(L.T @ L - C - offset * np.eye(9)).max() <= 1e-14 * np.trace(C)
    if noise == 0.0:  # v0 is then vec(E) of the true pose up to scale and sign
        e = sc.E.ravel() / np.linalg.norm(sc.E)
        assert min(np.abs(v0 - e).max(), np.abs(v0 + e).max()) < 1e-7


@pytest.mark.parametrize("ratio", [0.7, 1.0])
def test_start_factor_near_equal_smallest_eigenvalues(ratio):
    """λ₀/λ₁ = 0.7: inverse iteration cannot settle in its 40 steps, the eigendecomposition
    decides (offset 0, LᵀL = C, v0 its eigenvector). A double eigenvalue (1.0): whichever path,
    v0 lies in the eigenspace and LᵀL = C + offset·I."""
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(9, 9)))
    d = np.array([ratio * 1e-3, 1e-3, 0.05, 0.1, 0.1, 0.12, 0.15, 0.2, 0.27])
    C = (Q * d) @ Q.T
    C = 0.5 * (C + C.T)
    L, offset, v0 = _core.start_factor(C)
    assert np.abs(L.T @ L - C - offset * np.eye(9)).max() <= 1e-14
    if ratio < 1.0:
        assert offset == 0.0
        assert min(np.abs(v0 - Q[:, 0]).max(), np.abs(v0 + Q[:, 0]).max()) < 1e-10
    else:
        assert np.linalg.norm(Q[:, :2].T @ v0) == pytest.approx(1.0, abs=1e-10)


def test_newton_reports_the_costs_of_C_not_of_its_shifted_factor():
    """refine works on LᵀL = C + εI; the costs it reports are eᵀCe (to ~1e-16·tr C), also from a
    start that is not a rotation, and `derivatives`' f agrees with it."""
    sc, p = _scene(4, noise=2.0)
    C = p.C_scaled
    R0, t0 = 1.3 * sc.R, sc.t
    got = core.refine(C, R0, t0)
    e0 = (skew(t0 / np.linalg.norm(t0)) @ R0).ravel()
    assert got.initial_cost == pytest.approx(e0 @ C @ e0, abs=1e-15 * np.trace(C))
    e1 = (skew(got.t) @ got.R).ravel()
    assert got.cost == pytest.approx(e1 @ C @ e1, abs=1e-15 * np.trace(C))
    f0, *_ = _core.derivatives(C, got.R, got.t)
    assert f0 == pytest.approx(got.cost, abs=1e-15 * np.trace(C))


def test_one_ulp_roundings_are_nextafter():
    """up/down of the error analysis (common.hpp, inline bit arithmetic) are exactly
    nextafter(x, ±∞), at zeros, subnormals, the largest float, infinities and NaN too."""
    rng = np.random.default_rng(2)
    tiny, big = np.nextafter(0.0, 1.0), np.finfo(float).max
    x = np.concatenate([rng.normal(size=1000) * 10.0 ** rng.uniform(-300, 300, 1000),
                        [0.0, -0.0, tiny, -tiny, 2 * tiny, big, -big, np.inf, -np.inf, 1.0,
                         -1.0, np.finfo(float).tiny, -np.finfo(float).tiny, np.nan]])
    up, down = _core.ulp_bounds(x)
    with np.errstate(over="ignore"):  # nextafter(±max, ±∞) = ±∞ is the point
        np.testing.assert_array_equal(up, np.nextafter(x, np.inf))
        np.testing.assert_array_equal(down, np.nextafter(x, -np.inf))


def test_min_eig_estimate_is_from_above_and_close():
    """The estimate that aims the multiplier guess (linalg.hpp): λ_min ≤ estimate, within a
    few per cent unless the two smallest eigenvalues are close; refused when not SPD."""
    rng = np.random.default_rng(1)
    rel = []
    for _ in range(300):
        Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
        d = 10.0 ** rng.uniform(-6, 0, 8)
        S = (Q * d) @ Q.T
        S = 0.5 * (S + S.T)
        ok, est = _core.min_eig_estimate(S)
        lo = np.linalg.eigvalsh(S)[0]
        assert ok and est >= lo * (1 - 1e-9)
        rel.append((est - lo) / lo)
    assert np.median(rel) < 1e-3
    ok, _ = _core.min_eig_estimate(np.diag([1.0, 1, 1, 1, 1, 1, 1, -1e-3]))
    assert not ok


def test_jacobi_min_eigenvalue_matches_numpy():
    """λ_min of the small symmetric matrices the searches probe (cyclic Jacobi, linalg.hpp)
    against LAPACK (numpy.linalg.eigvalsh): within 10·n·u·‖S‖_F for random, widely scaled,
    integer-spectrum (repeated eigenvalues) and nearly diagonal matrices of sizes 1 to 8; exact
    for zero and diagonal ones; NaN for non-finite input."""
    rng = np.random.default_rng(4)
    u = 2.0**-53
    for n in range(1, 9):
        for k in range(400):
            A = rng.normal(size=(n, n))
            A = A + A.T
            if k % 4 == 1:
                A *= 10.0 ** rng.uniform(-150, 150)
            elif k % 4 == 2:
                Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
                A = Q @ np.diag(np.round(rng.normal(size=n))) @ Q.T
                A = 0.5 * (A + A.T)
            elif k % 4 == 3:
                A = np.diag(rng.normal(size=n)) + 1e-9 * A
            got = _core.min_eigenvalue_small(np.ascontiguousarray(A))
            ref = np.linalg.eigvalsh(A)[0]
            assert abs(got - ref) <= 10 * n * u * np.linalg.norm(A), (n, k)
    assert _core.min_eigenvalue_small(np.zeros((5, 5))) == 0.0
    assert _core.min_eigenvalue_small(np.diag([3.0, -1.0, 2.0])) == -1.0
    assert _core.min_eigenvalue_small(np.array([[5e-324]])) == 5e-324
    assert np.isnan(_core.min_eigenvalue_small(np.array([[np.nan, 0.0], [0.0, 1.0]])))
    assert np.isnan(_core.min_eigenvalue_small(np.diag([np.inf, 1.0])))
    with pytest.raises(ValueError, match="square"):
        _core.min_eigenvalue_small(np.eye(9))


@pytest.mark.parametrize("seed", range(4))
def test_newton_gradient_and_hessian_match_finite_differences(seed):
    """g and H of the Newton step against central differences of the pulled-back cost
    f(ω, δ) = eᵀCe at E = [normalise(t + Bδ)]× R exp([ω]×)."""
    from npoint.geometry import so3_exp

    rng = np.random.default_rng(seed)
    sc, p = _scene(seed, noise=3.0)
    R = so3_exp(rng.normal(size=3) * 0.3) @ sc.R
    t = sc.t + 0.2 * rng.normal(size=3)
    t /= np.linalg.norm(t)
    f0, g, H, B = _core.derivatives(p.C_scaled, R, t)

    def f(xi):
        tt = t + B.T @ xi[3:]
        tt /= np.linalg.norm(tt)
        e = (skew(tt) @ R @ so3_exp(xi[:3])).ravel()
        return e @ p.C_scaled @ e

    assert f(np.zeros(5)) == pytest.approx(f0, rel=1e-12)
    h = 1e-5
    I5 = np.eye(5)
    g_fd = np.array([(f(h * I5[a]) - f(-h * I5[a])) / (2 * h) for a in range(5)])
    H_fd = np.array([[(f(h * (I5[a] + I5[b])) - f(h * (I5[a] - I5[b]))
                       - f(h * (I5[b] - I5[a])) + f(-h * (I5[a] + I5[b]))) / (4 * h * h)
                      for b in range(5)] for a in range(5)])
    assert np.abs(g - g_fd).max() <= 1e-7 * max(1.0, np.abs(g).max())
    assert np.abs(H - H_fd).max() <= 1e-4 * max(1.0, np.abs(H).max())


def _Q(lam, C):
    form = formulations.get("adjugate")
    C0 = np.zeros((15, 15))
    C0[:9, :9] = C
    return C0 - np.einsum("k,kij->ij", lam, form.A), form


@pytest.mark.parametrize("seed", [0, 4, 7, 27])
def test_multipliers_in_the_original_frame_are_stationary_and_psd(seed):
    """Rebuild Q(λ) in numpy from the constraint matrices and the certificate's λ (mapped back
    from the canonical frame): Q(λ)x̂ ≈ 0 and λ_min(Q) ≥ −δ."""
    sc, p = _scene(seed)
    est = npoint.solve(sc.f1, sc.f2)
    c = est.certificate
    Q, form = _Q(np.array(c["lam"]), p.C)
    x = form.lift(est.R, est.t)
    assert np.linalg.norm(Q @ x) <= 1e-12 * np.trace(p.C)
    assert np.linalg.eigvalsh(Q)[0] >= -c["delta"]


@pytest.mark.parametrize("seed,kw", [(0, {}), (7, {}), (3, {"fov_deg": 60.0}),
                                     (5, {"noise_px": 0.0}), (9, {"translation_length": 0.05})])
def test_core_delta_is_proved_exactly_and_bounds_hold(seed, kw):
    """The core's claim Q(λ) + δI ≻ 0 for the exact C, decided by an exact LDLᵀ over ℚ, and
    its upper bound ≥ the exact cost at the returned (float) pose."""
    kw = {"noise_px": 0.5, **kw}
    sc = npoint.make_scene(40, seed=seed, **kw)
    p = Problem.from_bearings(sc.f1, sc.f2)
    est = npoint.solve(sc.f1, sc.f2)
    c = est.certificate
    Cx = _exact_C(p.f1, p.f2)
    form = formulations.get("adjugate")
    Qx = np.full((15, 15), Fraction(0), dtype=object)
    Qx[:9, :9] = Cx
    Qx = Qx - np.tensordot(np.array([Fraction(v) for v in c["lam"]], dtype=object),
                           ex.fractions(form.A), axes=1)
    assert ex.is_positive_definite(Qx + Fraction(c["delta"]) * ex.eye(15))
    e = ex.fractions(est.E.ravel())
    cost_x = e.dot(Cx.dot(e))
    assert Fraction(c["upper_bound"]) >= cost_x
    assert Fraction(c["lower_bound"]) <= cost_x
    assert c["cost"] >= 0 and c["lower_bound"] <= c["upper_bound"]


def test_cheirality_and_statistic_match_numpy():
    sc, p = _scene(2)
    est = npoint.solve(sc.f1, sc.f2)
    assert est.n_in_front == refgeo.count_in_front(p.f1, p.f2, est.R, est.t)
    assert est.n_in_front == refgeo.best_in_front(est.E, p.f1, p.f2)
    assert est.pure_rotation_statistic == pytest.approx(
        refgeo.pure_rotation_statistic(p.f1, p.f2, est.R), rel=1e-12)


@pytest.mark.parametrize("n", [8, 9, 10, 11, 31])
def test_row_passes_in_pairs_and_the_odd_row(n):
    """The row passes take two rows per step (src/npoint_core/simd.hpp) and an odd last row
    alone: C, the cheirality counts of all four poses and the statistic against numpy for even
    and odd N; a non-unit or NaN row is found in either lane and in the last row."""
    sc = npoint.make_scene(n, 0.5, seed=n, fov_deg=90.0)
    p = Problem.from_bearings(sc.f1, sc.f2)
    C, _, bound = core.data_matrix(p.f1, p.f2)
    assert np.abs(C - refgeo.data_matrix(p.f1, p.f2)).max() <= bound
    E = skew(sc.t) @ sc.R
    for R, t in refgeo.pose_candidates(E):
        *_, here = _core.cheirality(p.f1, p.f2, np.ascontiguousarray(R), np.ascontiguousarray(t))
        assert here == refgeo.count_in_front(p.f1, p.f2, R, t)
        assert _core.pure_rotation_statistic(p.f1, p.f2, np.ascontiguousarray(R)) == (
            pytest.approx(refgeo.pure_rotation_statistic(p.f1, p.f2, R), rel=1e-14))
    ref = npoint.solve(p.f1, p.f2)
    for k in range(n):
        scaled = p.f1.copy()
        scaled[k] *= 3.0
        est = npoint.solve(scaled, p.f2)  # row k must be normalised, wherever it is
        assert np.array_equal(est.R, npoint.solve(core.unit_rows(scaled), p.f2).R), k
        assert rot_err(est.R, ref.R) < 1e-9
        bad = p.f2.copy()
        bad[k, 2] = np.nan
        with pytest.raises(ValueError, match=f"f2 row {k} contains NaN"):
            npoint.solve(p.f1, bad)


@pytest.mark.parametrize("fov", [360.0, 60.0])
def test_cheirality_picks_the_same_pose_from_any_of_the_four(fov):
    """The one-pass chooser (twisted pair by the identity xᵀH g = 2(xᵀt)(tᵀg) − xᵀg) against
    the numpy reference, which counts each of the four factorisations of E separately."""
    for seed in range(5):
        sc, p = _scene(seed, fov)
        E = skew(sc.t) @ sc.R
        counts = [refgeo.count_in_front(p.f1, p.f2, R, t) for R, t in refgeo.pose_candidates(E)]
        for R, t in refgeo.pose_candidates(E):
            Rc, tc, front, here = _core.cheirality(p.f1, p.f2, np.ascontiguousarray(R),
                                                   np.ascontiguousarray(t))
            assert here == refgeo.count_in_front(p.f1, p.f2, R, t)
            assert front == max(counts) and rot_err(Rc, sc.R) < 1e-9
            assert np.allclose(tc, sc.t / np.linalg.norm(sc.t), atol=1e-12)


def test_gnc_step_matches_numpy():
    """One inner round of Algorithm 2: Newton on C(w)/trace from the pose, then residuals."""
    sc = npoint.make_scene(80, 1.0, seed=9, outlier_fraction=0.2)
    p = Problem.from_bearings(sc.f1, sc.f2)
    w = np.random.default_rng(2).uniform(0, 1, 80)
    R0, t0 = sc.R, sc.t + 0.01
    R, t, r, ok = _core.gnc_step(p.f1, p.f2, w, R0, t0, 3, 6)
    C = refgeo.data_matrix(p.f1, p.f2, w)
    ref = refine(C / np.trace(C), R0, t0, max_iter=3, max_retries=6)
    assert ok and rot_err(ref.R, R) < 1e-9 and np.allclose(ref.t, t, atol=1e-11)
    E = skew(t) @ R
    assert np.allclose(r, np.einsum("ij,jk,ik->i", p.f1, E, p.f2), atol=1e-15)
    assert not _core.gnc_step(p.f1, p.f2, np.zeros(80), R0, t0, 3, 6)[3]


def test_batch_threads_give_identical_results():
    scs = [npoint.make_scene(50, 0.5, seed=s) for s in range(40)]
    one = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], workers=1)
    two = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], workers=2)
    assert np.array_equal(one.R, two.R) and np.array_equal(one.cost, two.cost)
    assert one.certified.all()


def test_core_releases_the_gil():
    """With a long switch interval a thread holding the GIL is never preempted: the main
    thread can only count while the other thread is inside the core if the core released it."""
    sc = npoint.make_scene(100, 0.5, seed=1)
    f1, f2 = np.tile(sc.f1, (20_000, 1)), np.tile(sc.f2, (20_000, 1))  # ~0.1 s in the core
    started = threading.Event()
    done = []

    def work():
        started.set()
        core.data_matrix(f1, f2)
        done.append(True)

    old = sys.getswitchinterval()
    sys.setswitchinterval(5.0)
    try:
        th = threading.Thread(target=work)
        th.start()
        started.wait()
        count = 0
        while not done and count < 200_000:
            count += 1
        th.join()
    finally:
        sys.setswitchinterval(old)
    assert count == 200_000


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed")
def test_build_without_a_compiler_fails_with_a_clear_message(tmp_path):
    env = {"PATH": "/usr/bin:/bin", "CXX": str(tmp_path / "no-such-compiler")}
    out = subprocess.run(["cmake", "-S", str(ROOT), "-B", str(tmp_path / "b")],
                         capture_output=True, text=True, env=env)
    assert out.returncode != 0
    assert "no C++ compiler found" in out.stdout + out.stderr
