"""`npoint reproduce` (§7 of the paper): every item at tiny size — its output files exist and
an independent property holds (ground truth, certified optima, the paper's own numbers).

Items that need OpenCV/PoseLib, nonmin-pose or the Strecha data skip when those are absent.
"""

from __future__ import annotations

import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from npoint.reproduce import methods, minimal, scenes
from npoint.reproduce.items import ITEMS, load
from npoint.reproduce.runner import Options, run

HAVE_CV = importlib.util.find_spec("cv2") is not None
HAVE_POSELIB = importlib.util.find_spec("poselib") is not None
needs_cv = pytest.mark.skipif(not HAVE_CV, reason="OpenCV not installed (extra baselines)")
needs_poselib = pytest.mark.skipif(not HAVE_POSELIB, reason="PoseLib not installed")


def _strecha() -> Path | None:
    from npoint.reproduce.real import default_data_dir

    return default_data_dir()


needs_data = pytest.mark.skipif(_strecha() is None, reason="Strecha data not present")


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def _run(name: str, tmp_path: Path, **kw) -> tuple[Path, list[dict], list[Path]]:
    kw.setdefault("workers", 1)
    opts = Options(out=tmp_path, progress=False, **kw)
    item = load(name)
    written = run(item, opts)
    out = opts.item_dir(name)
    assert (out / "results.csv").exists()
    assert (out / "report.md").exists() and (out / "summary.csv").exists()
    return out, _rows(out / "results.csv"), written


def _one_pair(tmp_path: Path, k: int = 1) -> Path:
    d = tmp_path / "pairs"
    d.mkdir()
    for p in sorted(_strecha().glob("*.npz"))[:k]:
        (d / p.name).symlink_to(p)
    return d


# --- command line ----------------------------------------------------------------------------

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "npoint.cli", "reproduce", *args],
                          capture_output=True, text=True)


def test_help_lists_every_item():
    p = _cli("--help")
    assert p.returncode == 0
    for name in [*ITEMS, "all"]:
        assert f"  {name} " in p.stdout


@pytest.mark.parametrize("args", [["fig99"], ["fig6", "--trials", "0"],
                                  ["fig6", "--levels", "0.33"], ["fig6", "--plot-only"],
                                  ["fig9", "--data", "/nonexistent/folder"],
                                  ["all", "--levels", "1"]])
def test_bad_input_is_one_line_exit_2(args, tmp_path):
    p = _cli(*args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr


def test_parser_does_not_load_the_items():
    code = ("import sys; from npoint.cli import build_parser; build_parser(); "
            "print(','.join(m for m in sys.modules if m.startswith('npoint.reproduce.') "
            "and m not in ('npoint.reproduce.cli', 'npoint.reproduce.items')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""


# --- building blocks -------------------------------------------------------------------------

def _true_E(sc):
    from npoint.geometry import essential

    E = essential(sc.R, sc.t)
    return E / np.linalg.norm(E)


def _closest(Es, E):
    Es = Es / np.linalg.norm(Es, axis=(1, 2), keepdims=True)
    return min(min(np.linalg.norm(e - E), np.linalg.norm(e + E)) for e in Es)


@pytest.mark.parametrize("solver", ["5pt", "7pt", "8pt"])
def test_minimal_solvers_are_exact_on_omnidirectional_noise_free_data(solver):
    if solver == "5pt" and not HAVE_POSELIB:
        pytest.skip("PoseLib not installed")
    rng, _ = scenes.seeds(0, 0, 1)
    sc = scenes.scene(rng, 20, 0.0)
    assert (sc.f1[:, 2] < 0).any()  # some points behind camera 1
    k = minimal.SAMPLE_SIZE[solver]
    assert _closest(minimal.candidates(solver, sc.f1[:k], sc.f2[:k]), _true_E(sc)) < 1e-9


@needs_cv
def test_opencv_five_point_sees_points_behind_the_camera():
    """The frame/antipode trick: OpenCV's pinhole solver recovers E although most of the
    sample is behind camera 1 or 2."""
    rng, _ = scenes.seeds(0, 0, 2)
    sc = scenes.scene(rng, 40, 0.0)
    idx = np.flatnonzero((sc.f1[:, 2] < 0) | (sc.f2[:, 2] < 0))[:5]
    assert len(idx) == 5
    Es = minimal.five_point_opencv(sc.f1[idx], sc.f2[idx])
    assert _closest(Es, _true_E(sc)) < 1e-8


def test_ransac_iteration_counts_are_the_papers():
    """§7.4.2: 45 % outliers, 99 % confidence → at least 90, 301, 548 iterations."""
    from npoint.reproduce.ransac import _iterations_needed

    got = [int(np.ceil(_iterations_needed(0.55, s, 0.99))) for s in (5, 7, 8)]
    assert got == [90, 301, 548]


def test_bearing_ransac_recovers_the_pose_with_outliers():
    rng, rm = scenes.seeds(3, 0, 0)
    sc = scenes.scene(rng, 100, 0.5, outlier_fraction=0.3)
    p = methods.ransac(sc.f1, sc.f2, "8pt", rm)
    er, et = methods.errors(sc.R, sc.t, p)
    assert er < 0.5 and et < 2.0
    assert p.info["inliers"] <= int((~sc.outliers).sum()) + 3


def test_eigen_gradient_and_fixed_point():
    from npoint.geometry import so3_exp
    from npoint.reproduce.eigen import _lambda_and_gradient, eigen_solve

    rng, _ = scenes.seeds(4, 0, 0)
    sc = scenes.scene(rng, 30, 1.0)
    R = so3_exp([0.05, -0.1, 0.2]) @ sc.R
    _, g, _ = _lambda_and_gradient(R, sc.f1, sc.f2)
    h = 1e-6
    num = [(_lambda_and_gradient(so3_exp(h * e) @ R, sc.f1, sc.f2)[0]
            - _lambda_and_gradient(so3_exp(-h * e) @ R, sc.f1, sc.f2)[0]) / (2 * h)
           for e in np.eye(3)]
    np.testing.assert_allclose(g, num, rtol=1e-5, atol=1e-12)
    sc0 = scenes.scene(scenes.seeds(4, 0, 1)[0], 30, 0.0)
    r = eigen_solve(sc0.f1, sc0.f2)
    assert methods.errors(sc0.R, sc0.t, methods.Pose(r.R, r.t, 0.0)) < (1e-6, 1e-6)


def test_scene_readings():
    rng, _ = scenes.seeds(5, 0, 0)
    lit = [scenes.scene(scenes.seeds(5, 0, s)[0], 10, 0.0, reading="literal") for s in range(30)]
    cube = [scenes.scene(scenes.seeds(5, 0, s)[0], 10, 0.0) for s in range(30)]
    assert max(s.settings["translation_length"] for s in lit) <= 2.0
    assert max(s.settings["translation_length"] for s in cube) > 2.0  # cube corners: ≤ 2√3
    clean = scenes.scene(scenes.seeds(5, 0, 0)[0], 200, 0.0, reading="opengv")
    noisy = scenes.scene(scenes.seeds(5, 0, 0)[0], 200, 4.0, reading="opengv")
    ang = np.arccos(np.clip(np.einsum("ij,ij->i", clean.f1, noisy.f1), -1, 1))
    assert ang.max() <= np.sqrt(2) * 4.0 / 800 * (1 + 1e-9)  # uniform in [−σ, σ]²


# --- items -----------------------------------------------------------------------------------

def test_table2_sizes_match_the_paper(tmp_path):
    out, rows, _ = _run("table2", tmp_path)
    by = {r["formulation"]: r for r in rows}
    assert (by["zhao"]["domain"], by["zhao"]["variables"], by["zhao"]["constraints"]) == \
        ("S^12", "78", "7")
    assert (by["briales"]["domain"], by["briales"]["variables"]) == ("S^40", "820")
    assert by["briales"]["paper_constraints"] == "536"
    assert by["briales"]["constraints"] == "506"


def test_briales_constraint_count_is_maximal_and_exact():
    """Every quadratic form constant on the lift is used: 820 − rank of the lifted monomials
    on SO(3) × S² = 505 vanishing forms, plus y² = 1; all exactly zero on lifted points and
    linearly independent."""
    from npoint.formulations_briales import briales
    from npoint.sdp.svec import svec

    f = briales()
    rng = np.random.default_rng(0)
    M = []
    for R in _rotations(rng, 600):
        x = f.lift(R, rng.normal(size=3))
        assert np.abs(f.constraint_values(x)).max() < 1e-12
        M.append(np.outer(x, x)[np.triu_indices(40)])
    s = np.linalg.svd(np.array(M), compute_uv=False)
    assert 820 - int(np.sum(s > 1e-9 * s[0])) + 1 == f.m
    assert np.linalg.matrix_rank(svec(f.A)) == f.m


def test_briales_sdp_finds_the_certified_optimum():
    sc = scenes.scene(scenes.seeds(6, 0, 0)[0], 40, 0.5)
    p, best = methods.briales_sdp(sc.f1, sc.f2), methods.ours_fast(sc.f1, sc.f2)
    assert best.info["certified"]
    # tight here: the SDP value equals the certified optimum to clarabel's accuracy (~1e-5)
    assert abs(p.info["sdp_value"] / best.info["cost"] - 1) < 1e-4
    assert methods.errors(best.R, best.t, p) < (1e-3, 1e-3)


def _rotations(rng, k):
    for _ in range(k):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        yield q * np.sign(np.linalg.det(q))


@needs_poselib
def test_fig6_exact_at_zero_noise_and_files(tmp_path):
    out, rows, written = _run("fig6", tmp_path, trials=2, levels=(0.0, 2.0))
    assert (out / "fig6.png").exists()
    zero = [r for r in rows if float(r["level"]) == 0.0]
    assert {r["method"] for r in zero} == set(methods_in_accuracy())
    for r in zero:
        # Algorithm 1 unpolished inherits the SDP solver's accuracy (√ of its residual)
        tol = 1e-3 if r["method"] == "ours-sdp" else 1e-6
        assert float(r["rot_err"]) < tol and float(r["tran_err"]) < tol, r


def methods_in_accuracy():
    from npoint.reproduce.accuracy import METHODS

    return [m for m in METHODS if methods.available(m)]


@needs_poselib
def test_ours_beats_the_8_point_method_at_n10_2px():
    """The issue's property: on a fixed seed set, median ε_rot of ours ≤ that of 8pt."""
    from npoint.reproduce.accuracy import run_fig6

    rows = []
    for s in range(30):
        rows += run_fig6({"level": 2.0, "li": 20, "seed": s, "reading": "default",
                          "methods": ["8pt", "ours-fast", "ours-sdp"]})
    med = {m: np.median([float(r["rot_err"]) for r in rows if r["method"] == m])
           for m in ("8pt", "ours-fast", "ours-sdp")}
    assert med["ours-fast"] <= med["8pt"] and med["ours-sdp"] <= med["8pt"]


@needs_poselib
def test_fig7_no_method_beats_the_certified_optimum(tmp_path):
    out, rows, _ = _run("fig7", tmp_path, trials=1, levels=(10.0, 50.0))
    assert (out / "fig7.png").exists()
    ratios = [float(r["cost_ratio"]) for r in rows if r["cost_ratio"]]
    assert len(ratios) == len(rows) and min(ratios) >= 1 - 1e-7


def test_fig10_pure_rotation_and_resume(tmp_path):
    out, rows, _ = _run("fig10", tmp_path, trials=2, levels=(0.0, 2.0), workers=2)
    assert (out / "fig10.png").exists()
    for r in rows:
        if float(r["level"]) == 0.0:
            assert float(r["tran_err"]) == 90.0 and float(r["statistic"]) < 5e-3
            assert float(r["rot_err"]) < 0.2
        else:
            assert float(r["statistic"]) > 0.1 and float(r["tran_err"]) < 1.0
    n = len(rows)
    _, rows2, _ = _run("fig10", tmp_path, trials=2, levels=(0.0, 2.0))
    assert len(rows2) == n  # resumed: nothing re-run
    _, rows3, _ = _run("fig10", tmp_path, trials=3, levels=(0.0, 2.0))
    assert len(rows3) == n + 2 * 2  # one more seed at two levels, two methods
    figs = tmp_path / "figs"
    _, rows4, written = _run("fig10", tmp_path, trials=3, levels=(0.0, 2.0), plot_only=True,
                             figures=figs)
    assert len(rows4) == len(rows3)
    assert sorted(p.name for p in figs.iterdir()) == ["fig10.png"]


def test_fig11_adjugate_certifies_where_11_does(tmp_path):
    out, rows, _ = _run("fig11", tmp_path, trials=2, levels=(2.0,))
    assert (out / "fig11.png").exists() and (out / "fig11_certified.png").exists()
    by = {}
    for r in rows:
        by.setdefault((r["noise"], r["n"], r["motion"], r["seed"]), {})[r["formulation"]] = r
    for cell in by.values():
        assert int(cell["adjugate"]["certified"]) >= int(cell["zhao"]["certified"])


def test_fig12_all_losses_succeed_without_outliers_and_fail_on_noise(tmp_path):
    out, rows, _ = _run("fig12", tmp_path, trials=1, levels=(0.0, 1.0))
    assert (out / "fig12.png").exists() and (out / "tolerance.csv").exists()
    for r in rows:
        assert int(r["success"]) == (float(r["level"]) == 0.0), r


def test_fig13_robust_and_ransac_without_outliers(tmp_path):
    out, rows, _ = _run("fig13", tmp_path, trials=1, levels=(0.0,))
    assert (out / "fig13.png").exists()
    assert {r["method"] for r in rows} >= {"robust-welsch", "ransac-8pt"}
    assert all(float(r["rot_err"]) < 0.5 for r in rows)


@needs_poselib
def test_table1_and_timing(tmp_path):
    out, rows, _ = _run("table1", tmp_path, trials=1)
    assert (out / "table1.png").exists()
    by = {r["method"]: r for r in rows}
    assert float(by["briales-sdp"]["cost_ratio"]) <= 1 + 1e-6  # tight here
    assert all(r["ok"] == "1" for r in rows)
    out, rows, _ = _run("timing", tmp_path, trials=2)
    for r in rows:
        if r["method"].startswith("ours-sdp"):
            assert float(r["sdp_seconds"]) <= float(r["seconds"])


@needs_data
@needs_poselib
def test_fig9_ground_truth_accuracy(tmp_path):
    out, rows, _ = _run("fig9", tmp_path, trials=2, data=_one_pair(tmp_path, 2))
    assert (out / "fig9.png").exists()
    gt = [r for r in rows if r["filter"] == "gt" and r["method"] == "ours-fast"]
    assert len(gt) == 2 and all(float(r["rot_err"]) < 0.5 for r in gt)


@needs_data
@needs_cv
def test_fig14_and_robust_timing_on_real_pairs(tmp_path):
    data = _one_pair(tmp_path)
    out, rows, _ = _run("fig14", tmp_path, trials=1, data=data)
    assert (out / "fig14.png").exists()
    pl = [r for r in rows if r["method"] == "opencv-5pt"]
    assert pl and float(pl[0]["rot_err"]) < 1.0
    out, rows, _ = _run("robust-timing", tmp_path, trials=1, data=data)
    syn = {r["method"]: r for r in rows if r["kind"] == "synthetic"}
    assert int(syn["robust-welsch"]["success"]) == 1
    # GNC rounds: τ² from 1e3 down to 6e-7 by 1.3 per round is at most 81 rounds
    assert int(syn["robust-welsch"]["iterations"]) <= 81


def test_interleaved_order_is_a_seeded_permutation_with_varying_neighbours():
    """Timing items order the methods per scene by a seeded permutation: reproducible, every
    method once, and (unlike a rotation) each method follows different ones across scenes."""
    from npoint.reproduce.runner import interleaved

    names = ["a", "b", "c", "d", "e"]
    orders = [interleaved(names, seed) for seed in range(60)]
    assert all(sorted(o) == names for o in orders)
    assert orders[7] == interleaved(names, 7) and len({tuple(o) for o in orders}) > 30
    before_b = {o[o.index("b") - 1] for o in orders if o.index("b") > 0}
    assert before_b == {"a", "c", "d", "e"}
