import numpy as np
import pytest

import npoint
from npoint import losses
from npoint.geometry import rotation_error_deg as rot_err
from npoint.geometry import translation_error_deg as tr_err

R_GRID = np.concatenate([-np.logspace(-6, 0, 40), np.logspace(-6, 0, 40)])


@pytest.mark.parametrize("name", losses.LOSSES)
@pytest.mark.parametrize("tau", [1e-3, 0.1])
def test_weight_is_rho_prime_over_r(name, tau):
    L = losses.get(name)
    r = R_GRID[np.abs(np.abs(R_GRID) - tau) > 1e-3 * tau]  # skip the kink of non-smooth losses
    h = 1e-7 * np.maximum(np.abs(r), tau)
    d = (L.rho(r + h, tau) - L.rho(r - h, tau)) / (2 * h)
    np.testing.assert_allclose(L.weight(r, tau), d / r, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("name", losses.LOSSES)
def test_black_rangarajan_duality(name):
    """ρ(r) = min_w ½wr² + Ψ(w), attained at w(r) (our normalisation, see npoint.losses)."""
    L = losses.get(name)
    tau = 0.05
    r = R_GRID
    w = L.weight(r, tau)
    lp = lambda ww: 0.5 * ww * r**2 + L.psi(ww, tau)  # noqa: E731
    np.testing.assert_allclose(lp(np.clip(w, 1e-300, 1)), L.rho(r, tau), rtol=1e-9, atol=1e-15)
    grid = np.linspace(1e-6, 1, 400)[:, None]
    others = 0.5 * grid * r**2 + L.psi(grid, tau)
    assert np.all(others >= L.rho(r, tau) - 1e-12)


def test_paper_welsch_objective_as_printed_is_off_by_two():
    """Eq. (30) with Ψ of Eq. (31) and w of Eq. (32) does not reproduce ρ of Eq. (29):
    the minimiser of w r² + Ψ(w) is exp(−2r²/τ²)."""
    L = losses.get("welsch")
    tau, r = 0.05, np.array([0.01, 0.03, 0.1])
    w32 = np.exp(-(r**2) / tau**2)
    printed = w32 * r**2 + L.psi(w32, tau)
    assert np.all(np.abs(printed - L.rho(r, tau)) > 1e-6)
    w_opt = np.exp(-2 * r**2 / tau**2)
    grid = np.linspace(1e-9, 1, 20001)[:, None]
    best = grid[np.argmin(grid * r**2 + L.psi(grid, tau), axis=0), 0]
    np.testing.assert_allclose(best, w_opt, atol=1e-4)


def test_convexity_radius():
    for name in ("welsch", "cauchy", "geman-mcclure", "tukey", "smooth-truncated-quadratic"):
        L = losses.get(name)
        tau = 0.1
        a = L.convex_radius(tau)
        r = np.linspace(-a, a, 2001)
        h = 1e-5
        d2 = (L.rho(r + h, tau) - 2 * L.rho(r, tau) + L.rho(r - h, tau)) / h**2
        assert d2.min() > -1e-3
        r_out = np.array([1.05 * a])
        d2o = (L.rho(r_out + h, tau) - 2 * L.rho(r_out, tau) + L.rho(r_out - h, tau)) / h**2
        assert d2o[0] < 0
        assert L.tau_for_convexity(0.3) == pytest.approx(0.3 / L.convex_factor)


def test_zero_outliers_low_noise_equals_solve():
    """Every residual is inside the τ_min acceptance radius: the inlier set is everything and
    the refit is the plain solve."""
    sc = npoint.make_scene(100, 0.1, seed=3)
    rob = npoint.solve_robust(sc.f1, sc.f2)
    est = npoint.solve(sc.f1, sc.f2)
    assert rob.success and rob.inliers.all()
    assert rot_err(est.R, rob.R) < 1e-8
    assert rob.estimate.cost == pytest.approx(est.cost, rel=1e-10)


def test_zero_outliers_at_half_pixel_drop_only_the_noise_tail():
    """Finding: at 0.5 px the paper's τ²_min = 6e-7 and w > 0.1 reject inliers whose residual
    exceeds τ_min·√ln 10 ≈ 1.18e-3 (~10 % of them), and only those."""
    sc = npoint.make_scene(100, 0.5, seed=3)
    rob = npoint.solve_robust(sc.f1, sc.f2)
    radius = np.sqrt(6e-7 * np.log(10))
    r = np.abs(npoint.residuals(sc.f1, sc.f2, rob.estimate.E))
    assert 0.8 <= rob.inliers.mean() < 1.0
    assert r[rob.inliers].max() < 1.25 * radius
    assert r[~rob.inliers].min() > 0.8 * radius


def _paper_30(seed):
    return npoint.make_scene(100, 0.5, seed=seed, outlier_fraction=0.3,
                             translation_sampling="opengv-cube")


def test_welsch_30_percent_outliers_success_rate():
    ok = []
    for seed in range(50):
        sc = _paper_30(seed)
        r = npoint.solve_robust(sc.f1, sc.f2)
        ok.append(r.success and rot_err(sc.R, r.R) <= 0.15 and tr_err(sc.t, r.t) <= 0.5)
    assert np.mean(ok) >= 0.95


def test_welsch_30_percent_recall_of_recoverable_inliers():
    """Recall among the true inliers whose ground-truth residual is inside the final
    acceptance radius τ_min·√ln 10 (the others Algorithm 2 rejects by design)."""
    rec = []
    radius = np.sqrt(6e-7 * np.log(10))
    for seed in range(50):
        sc = _paper_30(seed)
        r = npoint.solve_robust(sc.f1, sc.f2)
        if not (r.success and rot_err(sc.R, r.R) <= 0.15):
            continue
        good = ~sc.outliers & (np.abs(npoint.residuals(sc.f1, sc.f2, sc.E)) < 0.8 * radius)
        rec.append((r.inliers & good).sum() / good.sum())
    assert np.median(rec) >= 0.95 and np.mean(rec) >= 0.95


@pytest.mark.xfail(strict=True, reason="finding: with Gaussian 0.5 px noise the paper's τ_min "
                   "rejects ~7-10 % of true inliers (median recall 0.93); docs/notes/robust.md")
def test_welsch_30_percent_recall_of_all_inliers():
    rec = []
    for seed in range(20):
        sc = _paper_30(seed)
        r = npoint.solve_robust(sc.f1, sc.f2)
        rec.append((r.inliers & ~sc.outliers).sum() / (~sc.outliers).sum())
    assert np.median(rec) >= 0.95


def test_all_outliers_is_a_reported_failure():
    rng = np.random.default_rng(0)
    f1, f2 = rng.normal(size=(100, 3)), rng.normal(size=(100, 3))
    r = npoint.solve_robust(f1, f2)
    assert not r.success and r.estimate is None and "inliers" in r.message
    d = r.to_dict()
    assert d["success"] is False


def test_robust_json_and_history(tmp_path):
    sc = _paper_30(1)
    r = npoint.solve_robust(sc.f1, sc.f2, loss="tukey")
    import json

    d = json.loads(r.to_json(tmp_path / "r.json"))
    assert d["loss"] == "tukey" and len(d["history"]) == r.iterations
    assert {"tau2", "cost", "inliers", "time"} <= set(d["history"][0])
    taus = [h["tau2"] for h in r.history]
    assert all(a > b for a, b in zip(taus, taus[1:], strict=False))


def test_bad_arguments():
    sc = npoint.make_scene(20, 0.5, seed=0)
    with pytest.raises(ValueError, match="unknown loss"):
        npoint.solve_robust(sc.f1, sc.f2, loss="l0")
    with pytest.raises(ValueError, match="decay must be > 1"):
        npoint.solve_robust(sc.f1, sc.f2, decay=0.5)
    with pytest.raises(ValueError, match="at least 8"):
        npoint.solve_robust(sc.f1[:5], sc.f2[:5])
