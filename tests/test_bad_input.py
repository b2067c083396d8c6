"""Bad input gets a clear TypeError/ValueError (API) or one line on stderr and exit 2 (CLI):
the cases an adversarial test found handled wrongly (issue 11)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import npoint
from npoint import verify
from npoint.geometry import rotation_error_deg


def run(*args, pre: str = "pass"):
    code = f"import sys; {pre}; from npoint.cli import main; sys.exit(main({list(args)!r}))"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def one_line_error(code, err, status=2, match=""):
    lines = err.strip().splitlines()
    assert code == status, err
    assert len(lines) == 1 and lines[0].startswith("npoint: error:"), err
    assert match in lines[0], lines[0]


@pytest.fixture(scope="module")
def scene():
    return npoint.make_scene(30, 0.5, seed=0)


@pytest.mark.parametrize("kind", ["complex", "bool", "str", "object"])
def test_non_real_arrays_are_refused_by_every_entry_point(scene, kind):
    f1 = {"complex": scene.f1 + 1e-3j, "bool": scene.f1 > 0,
          "str": scene.f1.astype(str), "object": scene.f1.astype(object)}[kind]
    for call in (lambda: npoint.solve(f1, scene.f2),
                 lambda: npoint.solve(f1, scene.f2, method="sdp"),
                 lambda: npoint.solve_many([f1], [scene.f2]),
                 lambda: npoint.solve_robust(f1, scene.f2),
                 lambda: verify.certify(f1, scene.f2, (scene.R, scene.t))):
        if kind == "object":  # object arrays of floats are numbers: accepted
            continue
        with pytest.raises(TypeError, match="real numeric"):
            call()
    with pytest.raises(TypeError, match="weights must be a real"):
        npoint.solve(scene.f1, scene.f2, weights=np.ones(30) + 0j)


def test_rows_of_extreme_magnitude_are_scaled_not_rejected(scene):
    """Rows beyond ~1e±154 over/underflowed the old normalisation and were rejected with an
    unrelated message ("R is not a rotation matrix", "all weights are zero")."""
    ref = npoint.solve(scene.f1, scene.f2)
    for s1, s2 in ((1e200, 1.0), (1e-200, 1e300), (1e-300, 1e-300)):
        est = npoint.solve(scene.f1 * s1, scene.f2 * s2)
        assert est.certified and rotation_error_deg(ref.R, est.R) < 1e-9


def test_solve_many_weights_must_match_each_problem():
    a, b = npoint.make_scene(19, 0.5, seed=1), npoint.make_scene(21, 0.5, seed=2)
    with pytest.raises(ValueError, match="weights has 1 entries for 2 problems"):
        npoint.solve_many([a.f1, b.f1], [a.f2, b.f2], weights=[np.ones(40)])
    with pytest.raises(ValueError, match=r"weights\[0\]: weights must have shape \(19,\)"):
        npoint.solve_many([a.f1, b.f1], [a.f2, b.f2], weights=[np.ones(21), np.ones(19)])
    with pytest.raises(ValueError, match="one"):
        npoint.solve_many([a.f1, b.f1], [a.f2, b.f2], weights=np.ones(40))


def test_sdp_solver_status_is_never_ignored(scene):
    """A solver that stops at its iteration limit gives no bound and no pose."""
    with pytest.raises(npoint.SolverError, match="MaxIterations"):
        npoint.solve(scene.f1, scene.f2, method="sdp", solver_options={"max_iter": 2})
    from npoint import formulations
    from npoint.problem import Problem
    from npoint.sdp import solve_sdp

    form = formulations.get("zhao")
    p = Problem.from_bearings(scene.f1, scene.f2)
    res = solve_sdp(form, form.objective(p.C_scaled), "clarabel", max_iter=2)
    assert res.quality == "failed" and not res.optimal
    ok = solve_sdp(form, form.objective(p.C_scaled), "clarabel")
    assert ok.quality in ("optimal", "inaccurate")


def test_options_are_validated(scene):
    with pytest.raises(ValueError, match="tol_rel"):
        npoint.solve(scene.f1, scene.f2, tol_rel=2.0)
    with pytest.raises(ValueError, match="tol_abs"):
        npoint.solve(scene.f1, scene.f2, tol_abs=-1.0)
    with pytest.raises(ValueError, match="polish=False applies to method='sdp'"):
        npoint.solve(scene.f1, scene.f2, polish=False)
    with pytest.raises(ValueError, match="init is used by the fast path"):
        npoint.solve(scene.f1, scene.f2, method="sdp", init=(scene.R, scene.t))
    with pytest.raises(TypeError, match="certify"):
        npoint.solve(scene.f1, scene.f2, certify="yes")


# ------------------------------------------------------------------------------------ CLI

@pytest.mark.parametrize("arrays, match", [
    ({"f1": np.ones((9, 3)) + 1j, "f2": np.ones((9, 3))}, "must be real numbers"),
    ({"f1": np.ones((9, 3), dtype=bool), "f2": np.ones((9, 3))}, "must be real numbers"),
])
def test_cli_refuses_non_real_files(tmp_path, arrays, match):
    p = tmp_path / "bad.npz"
    np.savez(p, **arrays)
    one_line_error(*run("solve", str(p))[::2], match=match)


def test_cli_refuses_deeply_nested_json(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text('{"f1": ' + "[" * 100_000 + "]" * 100_000 + "}")
    one_line_error(*run("solve", str(p))[::2], match="nested too deeply")


@pytest.mark.parametrize("args, match", [
    (["--translation", "inf"], "translation_length must be a finite"),
    (["--n", "1000000000"], "at most"),
    (["--noise", "nan"], "noise_px"),
])
def test_cli_synth_refuses_bad_scenes(tmp_path, args, match):
    code, _, err = run("synth", *args, "-o", str(tmp_path / "s.npz"))
    one_line_error(code, err, match=match)
    assert not (tmp_path / "s.npz").exists()


def test_cli_without_the_compiled_core_is_one_line(tmp_path):
    p = tmp_path / "s.npz"
    sc = npoint.make_scene(20, 0.5, seed=0)
    np.savez(p, f1=sc.f1, f2=sc.f2)
    code, _, err = run("solve", str(p), pre="sys.modules['npoint._core'] = None")
    one_line_error(code, err, match="compiled core")


def test_cli_check_exit_codes(tmp_path):
    sc = npoint.make_scene(30, 0.5, seed=3)
    cert = verify.certify(sc.f1, sc.f2, npoint.solve(sc.f1, sc.f2))
    good = cert.save(tmp_path / "c.json")
    code, out, err = run("check", str(good))
    assert code == 0 and "valid: CERTIFIED" in out and "tolerance" in out
    d = json.loads(good.read_text())
    d["cost"] *= 1.5
    (tmp_path / "forged.json").write_text(json.dumps(d))
    code, out, _ = run("check", str(tmp_path / "forged.json"))
    assert code == 1 and "INVALID" in out and "cost" in out
    (tmp_path / "junk.json").write_text("[1, 2]")
    one_line_error(*run("check", str(tmp_path / "junk.json"))[::2], match="not an npoint")
    np.savez(tmp_path / "s.npz", f1=sc.f1, f2=sc.f2)
    code, out, _ = run("check", str(good), "--data", str(tmp_path / "s.npz"))
    assert code == 0
    other = npoint.make_scene(30, 0.5, seed=4)
    np.savez(tmp_path / "o.npz", f1=other.f1, f2=other.f2)
    code, out, _ = run("check", str(good), "--data", str(tmp_path / "o.npz"))
    assert code == 1 and "digest" in out


@pytest.mark.parametrize("w", [1e-310, 1e-320, 1e-101, 1e101, 1e308])
def test_weights_beyond_the_representable_range_are_refused(w, tmp_path):
    """Subnormal weights once gave a NaN pose silently, 1e308 an OverflowError traceback."""
    sc = npoint.make_scene(20, 0.5, seed=0)
    weights = np.ones(20)
    weights[3] = w
    for call in (lambda: npoint.solve(sc.f1, sc.f2, weights=weights),
                 lambda: npoint.solve_robust(sc.f1, sc.f2, weights=weights)):
        with pytest.raises(ValueError, match=r"weights entry 3 is outside \[1e-100, 1e100\]"):
            call()
    f = tmp_path / "w.npz"
    np.savez(f, f1=sc.f1, f2=sc.f2, weights=weights)
    r = subprocess.run([sys.executable, "-m", "npoint", "solve", str(f)], capture_output=True,
                       text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    # the ends of the range are fine, and the pose does not depend on the scale
    a = npoint.solve(sc.f1, sc.f2, weights=np.full(20, 1e-100))
    b = npoint.solve(sc.f1, sc.f2, weights=np.full(20, 1e100))
    c = npoint.solve(sc.f1, sc.f2)
    assert a.certified and b.certified
    assert npoint.rotation_error_deg(a.R, c.R) < 1e-6 and npoint.rotation_error_deg(b.R, c.R) < 1e-6


def test_K_is_checked_and_accepted_in_every_documented_form(tmp_path, capsys):
    from npoint import io
    from npoint.cli import main

    K = np.array([[800.0, 0, 320], [0, 810, 240], [0, 0, 1]])
    x = np.array([[320.0, 240.0], [1120.0, 240.0], [0.0, 0.0]])
    ref = npoint.bearings(x, K)
    np.testing.assert_allclose(npoint.bearings(x, [800, 810, 320, 240]), ref, atol=1e-15)
    with pytest.raises(ValueError, match="upper triangular.*transposed"):
        npoint.bearings(x, K.T)
    sc = npoint.make_scene(30, 0.5, seed=2, fov_deg=60.0)
    px = [(f @ K.T)[:, :2] / (f @ K.T)[:, 2:] for f in (sc.f1, sc.f2)]
    f = tmp_path / "px.npz"
    np.savez(f, x1=px[0], x2=px[1], K=K)
    d = io.load(f, K="800,810,320,240")
    assert d.K_overridden
    np.testing.assert_allclose(d.f1, sc.f1 / np.linalg.norm(sc.f1, axis=1)[:, None], atol=1e-12)
    np.savetxt(tmp_path / "KT.txt", K.T)
    assert main(["solve", str(f), "--K", str(tmp_path / "KT.txt")]) == 2
    assert "transposed" in capsys.readouterr().err
    assert main(["solve", str(f), "--K", "800,810,320,240"]) == 0
    assert "--K replaces the intrinsics stored in" in capsys.readouterr().err


@pytest.mark.parametrize("shape", [(30, 4), (30, 3, 1), (90,), (3, 30)])
def test_a_badly_shaped_f2_is_named(scene, shape):
    """The fast path of as_pair (float64, C-contiguous f1) still names f2's own shape."""
    f2 = np.zeros(shape)
    with pytest.raises(ValueError, match=r"f2 must have shape \(N, 3\), got"):
        npoint.solve(np.ascontiguousarray(scene.f1), f2)
