"""The certified fast path (local solve + certificate) and the batch API."""

import numpy as np
import pytest
from conftest import multistart_min, random_rotation
from reference.local import eight_point

import npoint
from npoint import _core, core, verify
from npoint.geometry import rotation_error_deg as rot_err
from npoint.problem import Problem


def _resolution_deg(sc, est) -> float:
    """2·√(2δf/λ_min(H)) in degrees: how far apart two poses of equal computed cost may be
    when f is resolved to δf = 64·eps·f."""
    p = Problem.from_bearings(sc.f1, sc.f2)
    f, _, H, _ = _core.derivatives(p.C_scaled, est.R, est.t)
    lam = np.linalg.eigvalsh(H)[0]
    return float(np.degrees(2 * np.sqrt(2 * 64 * np.finfo(float).eps * f / lam)))


@pytest.mark.parametrize("noise, fov", [(0.5, 360.0), (2.0, 60.0)])
def test_fast_and_sdp_paths_agree_and_certify(noise, fov, tmp_path):
    fast_ok = sdp_ok = 0
    for seed in range(12):
        sc = npoint.make_scene(100, noise, seed=seed, fov_deg=fov)
        fast = npoint.solve(sc.f1, sc.f2)
        sdp = npoint.solve(sc.f1, sc.f2, method="sdp", formulation="adjugate", certify=True)
        fast_ok += fast.certified
        sdp_ok += sdp.certified
        if fast.certified and sdp.certified:
            assert fast.cost == pytest.approx(sdp.cost, rel=1e-10)
            # Poses agree to 1e-8° unless the minimiser itself is only determined more
            # loosely in double precision (small fields of view, ~6e-8° seen at 60°).
            assert rot_err(fast.R, sdp.R) < max(1e-8, _resolution_deg(sc, fast))
        if fast.certified and seed < 3:
            cert = verify.certify(sc.f1, sc.f2, fast)
            assert cert.certified
            assert verify.check(cert.save(tmp_path / f"c{seed}.json"))
    assert fast_ok == 12 and sdp_ok == 12  # the paper's scenes: every one certifies


def test_local_solver_converges_to_machine_precision():
    sc = npoint.make_scene(100, 0.5, seed=1)
    p = Problem.from_bearings(sc.f1, sc.f2)
    from npoint.geometry import decompose

    d = decompose(eight_point(p.C_scaled), p.f1, p.f2)
    loc = core.refine(p.C_scaled, d.R, d.t)
    assert loc.converged and loc.gradient_norm < 1e-13 and loc.iterations < 20
    assert loc.cost <= loc.initial_cost


def _adversarial_cases():
    rng = np.random.default_rng(2024)
    cases = []
    for k in range(6):
        sc = npoint.make_scene(60, 1.0, seed=100 + k)
        cases.append(("random-rotation", sc, (random_rotation(rng), rng.normal(size=3))))
    for k in range(3):
        sc = npoint.make_scene(60, 1.0, seed=200 + k)
        cases.append(("wrong-translation-sign", sc, (sc.R, -sc.t)))
    for k in range(3):
        sc = npoint.make_scene(60, 0.5, seed=300 + k, translation_length=0.02)
        cases.append(("near-pure-rotation", sc, None))
    for k in range(3):
        sc = npoint.make_scene(60, 0.5, seed=400 + k)
        pts = sc.points.copy()
        pts[:, 2] = 6.0 + 0.01 * pts[:, 0]
        f1 = pts / np.linalg.norm(pts, axis=1, keepdims=True)
        P2 = (pts - 1.0 * sc.t) @ sc.R
        f2 = P2 / np.linalg.norm(P2, axis=1, keepdims=True)
        noisy = npoint.make_scene(60, 0.5, seed=400 + k)
        f1 = f1 + (noisy.f1 - sc.f1) * 0.5
        sc.f1, sc.f2 = f1, f2
        cases.append(("planar", sc, (random_rotation(rng), rng.normal(size=3))))
    return cases


@pytest.mark.parametrize("case", _adversarial_cases(), ids=lambda c: c[0])
def test_adversarial_starts_never_certify_a_non_global_minimum(case):
    _, sc, init = case
    est = npoint.solve(sc.f1, sc.f2, init=init)
    p = Problem.from_bearings(sc.f1, sc.f2)
    best = min(multistart_min(sc.f1, sc.f2, 7), npoint.solve(sc.f1, sc.f2, method="sdp",
                                                    formulation="adjugate").cost)
    if est.certified:
        assert est.cost <= best * (1 + 1e-6) + 1e-12 * p.scale
    else:
        assert est.path == "uncertified"


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_escalation_from_a_local_minimum(seed):
    """20 px noise, 60° field of view: random starts often end in a local minimum (measured:
    ~1/3 of starts). The certificate must reject those and the path escalate to the
    certified global minimum."""
    sc = npoint.make_scene(20, 20.0, seed=seed, fov_deg=60.0)
    p = Problem.from_bearings(sc.f1, sc.f2)
    good = npoint.solve(sc.f1, sc.f2)
    assert good.certified
    rng = np.random.default_rng(seed)
    escalated = 0
    for _ in range(30):
        init = (random_rotation(rng), rng.normal(size=3))
        local = core.refine(p.C_scaled, *init).cost * p.scale  # solve's local solve
        est = npoint.solve(sc.f1, sc.f2, init=init)
        if local > good.cost * 1.01:  # the local solve alone is stuck in a worse basin
            escalated += 1
            assert est.path != "fast"
        assert est.certified and est.cost == pytest.approx(good.cost, rel=1e-8)
    assert escalated > 0


def test_solve_many_equals_a_loop_of_solve_on_mixed_sizes():
    scs = [npoint.make_scene(n, 0.5, seed=s) for s, n in enumerate([8, 12, 30, 100, 100, 250] * 3)]
    res = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs])
    for sc, r in zip(scs, res, strict=True):
        e = npoint.solve(sc.f1, sc.f2)
        assert r.certified == e.certified
        assert rot_err(e.R, r.R) < 1e-7
        assert r.cost == pytest.approx(e.cost, rel=1e-9, abs=1e-14 * sc.n)


def test_single_problem_path_is_bit_identical_to_the_batch_path():
    """npoint.solve (core.run_one → Engine.solve1) and solve_many (core.run → Engine.solve) run
    the same C++ solve: the same pose, cost and certificate to the last bit, weighted or not."""
    rng = np.random.default_rng(5)
    scs = [npoint.make_scene(n, 0.5, seed=s, fov_deg=fov)
           for s, (n, fov) in enumerate([(8, 360.0), (60, 60.0), (300, 90.0)])]
    ws = [None, rng.uniform(0.1, 3.0, 60), None]
    res = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], weights=ws)
    for sc, w, r in zip(scs, ws, res, strict=True):
        e = npoint.solve(sc.f1, sc.f2, weights=w)
        assert np.array_equal(e.R, r.R) and np.array_equal(e.t, r.t) and e.cost == r.cost
        assert e.certificate == r.certificate
        assert (e.n_in_front, e.local_iterations, e.pure_rotation_statistic) == (
            r.n_in_front, r.local_iterations, r.pure_rotation_statistic)


def test_run_one_agrees_with_the_batch_core_and_takes_every_start():
    """core.run_one (Engine.solve1) against core.run (Engine.solve) for one problem: the same
    scalars, pose and multipliers; a given start, the second-eigenvector start and
    certify=False go through; bad rows come back as the same error code and message."""
    from npoint import core

    sc = npoint.make_scene(50, 0.5, seed=3, fov_deg=60.0)
    f1, f2 = np.ascontiguousarray(sc.f1), np.ascontiguousarray(sc.f2)
    for kw, init in (({}, None), ({"start": "second-eigenvector"}, None),
                     ({"certify": False}, None), ({}, (sc.R, sc.t))):
        R, t, E, lam, s = core.run_one(f1, f2, None, init=init, **kw)
        batch_init = None if init is None else (sc.R[None], sc.t[None], np.array([True]))
        out = core.run(f1, f2, None, np.array([0, 50]), init=batch_init, **kw)
        assert s == tuple(out.s[0].tolist())
        assert np.array_equal(R, out.R[0]) and np.array_equal(t, out.t[0])
        assert np.array_equal(E, out.E[0])
        assert lam.tolist() == (out.lam[0] * core.scale(out, 0)).tolist()
        if kw.get("certify", True):
            assert core.certificate_from(s, lam.tolist()) == core.certificate_dict(out, 0)
    bad = f1.copy()
    bad[7] = np.nan
    *_, s = core.run_one(bad, f2, None)
    with pytest.raises(ValueError, match="f1 row 7 contains NaN or inf"):
        core.raise_for_error(s)
    with pytest.raises(TypeError, match="init t must be a real numeric array"):
        core.run_one(f1, f2, None, init=(sc.R, None))
    with pytest.raises(TypeError, match="init R must be a real numeric array"):
        core.run_one(f1, f2, None, init=(sc.R * 1j, sc.t))


def test_certificate_is_built_on_first_read_and_equals_the_eager_one(tmp_path):
    """npoint.solve keeps the core's verdict pending (PendingCertificate): est.certified reads
    it without building the dict; the first read of est.certificate builds exactly
    certificate_from(s, lam) of the same core output and caches it; pickles, copies,
    dataclasses.replace and JSON see the dict; pickles of the previous layout (a plain
    ``certificate`` entry) load; dict subclasses are certificates like dicts."""
    import collections
    import copy
    import dataclasses
    import pickle

    from npoint import core

    for seed, fov in ((0, 360.0), (4, 60.0)):
        sc = npoint.make_scene(80, 0.5, seed=seed, fov_deg=fov)
        est = npoint.solve(sc.f1, sc.f2)
        pending = est.__dict__["certificate"]
        assert type(pending) is core.PendingCertificate
        assert est.certified is True and est.__dict__["certificate"] is pending
        *_, lam, s = core.run_one(sc.f1, sc.f2, None)
        of = core.PendingCertificate.of(s, lam)  # what solve builds, without the call
        assert pending[:2] == of[:2] and np.array_equal(pending[2], of[2])
        eager = core.certificate_from(s, lam.tolist())
        state = pickle.loads(pickle.dumps(est)).__dict__  # pickled while pending
        assert type(state["certificate"]) is dict and state["certificate"] == eager
        assert est.certificate == eager and est.certificate is est.certificate
        assert type(est.certificate) is dict and type(est.certificate["lam"][0]) is float
        assert copy.deepcopy(est).certificate == eager
        assert dataclasses.replace(est).certificate == eager
        est.to_json(tmp_path / "e.json")
        back = npoint.Estimate.from_json(tmp_path / "e.json")
        assert back.certificate["gap_abs"] == eager["gap_abs"] and back.certified
        # the previous layout: every field a plain instance entry, as old pickles restore it
        old = object.__new__(npoint.Estimate)
        old.__dict__.update({f.name: getattr(est, f.name) for f in dataclasses.fields(est)})
        assert old.certified and old.certificate == eager and "certificate" in old.to_dict()
        for kind in (collections.OrderedDict, lambda d: collections.defaultdict(int, d)):
            other = dataclasses.replace(est, certificate=kind(eager))
            assert other.certified is True and other.certificate == eager
    sc = npoint.make_scene(40, 0.5, seed=1)
    uncertified = npoint.solve(sc.f1, sc.f2, certify=False)
    assert uncertified.certificate is None and uncertified.certified is False
    bare = npoint.Estimate(np.eye(3), np.eye(3), np.ones(3) / 3**0.5, 0.0, 8, 8, False, 1.0)
    assert bare.certificate is None and not bare.certified
    bare.certificate = {"certified": True}
    assert bare.certified
    assert not object.__new__(npoint.Estimate).certified  # made without __init__


def test_estimate_of_the_fast_path_fills_every_field_by_name():
    """estimate_from_scalars builds the Estimate without __init__ (Estimate._of_fields, faster):
    each field must hold what its name says, with its type, the others their defaults; no key
    that is not a field; equal to the Estimate built by __init__ from the same values."""
    import dataclasses

    from npoint import core
    from npoint.solver import estimate_from_scalars

    sc = npoint.make_scene(60, 0.5, seed=2, fov_deg=60.0)
    R, t, E, lam, s = core.run_one(sc.f1, sc.f2, None)
    cert = core.PendingCertificate.of(s, lam)
    timings = {"total": 1.0}
    est = estimate_from_scalars(R, t, E, s, 77, cert, 5e-3, timings, npoint.Route.FAST)
    col = core.COL
    expected = {"E": E, "R": R, "t": t, "cost": s[col["cost"]], "n_points": 77,
                "n_in_front": int(s[col["in_front"]]),
                "pure_rotation": s[col["pure_rotation"]] < 5e-3,
                "pure_rotation_statistic": s[col["pure_rotation"]],
                "cost_before_polish": s[col["initial_cost"]], "method": "fast",
                "path": npoint.Route.FAST, "formulation": "adjugate", "backend": "none",
                "polished": True, "local_iterations": int(s[col["iterations"]]),
                "sdp_value": None, "rank_test": None, "sdp_iterations": 0, "timings": timings}
    assert est.n_in_front == 60 and est.local_iterations > 0
    for name, value in expected.items():
        got = getattr(est, name)
        assert type(got) is type(value), name
        assert (got is value) or np.array_equal(got, value), name
    assert est.__dict__["certificate"] is cert
    names = {f.name for f in dataclasses.fields(npoint.Estimate)}
    assert set(vars(est)) <= names and len(vars(est)) == 13
    for f in dataclasses.fields(npoint.Estimate):
        if f.name not in vars(est):
            assert getattr(est, f.name) == f.default, f.name
    by_init = npoint.Estimate(**{k: getattr(est, k) for k in names})
    assert repr(by_init) == repr(est)
    by_name = estimate_from_scalars(R, t, E, s, 60, cert, 5e-3, timings, npoint.Route.SDP,
                                    method="sdp", polished=False)
    assert (by_name.method, by_name.polished, by_name.path) == ("sdp", False, npoint.Route.SDP)


class _Subclass(np.ndarray):
    """An ndarray subclass: as_pair converts it to a plain array."""


def _python_built(f1, f2, w=None, init=None, certify=True, prt=5e-3, path=npoint.Route.FAST,
                  options=core.DEFAULT):
    """The estimate of one core run built in Python (core.run_one + estimate_from_scalars):
    the independent construction the binding's Engine.estimate1 must reproduce."""
    from npoint.solver import estimate_from_scalars

    R, t, E, lam, s = core.run_one(f1, f2, w, init, options, certify)
    cert = core.PendingCertificate.of(s, lam) if certify else None
    return estimate_from_scalars(R, t, E, s, len(f1), cert, prt, {"total": 0.0}, path)


def test_estimate_built_by_the_binding_equals_the_python_built_one():
    """npoint.solve's estimate is made by the binding (Engine.estimate1): exactly the fields of
    FAST_FIELDS, each of the type and value the Python construction gives (the others at
    their defaults), for the plain call, weights, a start pose, no certificate, other tolerances
    and inputs that as_pair converts first (lists, float32, big-endian, a subclass)."""
    import dataclasses
    import time

    from npoint.estimate import FAST_FIELDS

    sc = npoint.make_scene(50, 0.5, seed=3, fov_deg=60.0)
    w = np.linspace(0.5, 2.0, 50)
    opts = core.DEFAULT.with_tolerances(1e-9, None)
    calls = [
        ({}, {}), ({"weights": w}, {"w": w}),
        ({"init": (sc.R, sc.t)}, {"init": npoint.solver.check_init((sc.R, sc.t))}),
        ({"certify": False}, {"certify": False}),
        ({"tol_rel": 1e-9, "pure_rotation_threshold": 0.5}, {"options": opts, "prt": 0.5})]
    for kw, ref_kw in calls:
        t0 = time.perf_counter()
        est = npoint.solve(sc.f1, sc.f2, **kw)
        elapsed = time.perf_counter() - t0
        ref = _python_built(sc.f1, sc.f2, **ref_kw)
        assert tuple(vars(est)) == FAST_FIELDS, kw
        for name in FAST_FIELDS:
            # read as attributes (an instance dict the attribute lookup ignores passed once:
            # python/cpython#133912); the certificate as stored (reading it builds the dict)
            got = est.__dict__[name] if name == "certificate" else getattr(est, name)
            want = ref.__dict__[name]
            assert type(got) is type(want), (kw, name)
            if name == "timings":
                assert list(got) == ["total"] and 0.0 < got["total"] <= elapsed
            elif name == "certificate" and want is not None:
                assert got[:2] == want[:2] and np.array_equal(got[2], want[2])
                assert type(got[2]) is np.ndarray and got[2].shape == (23,)
                with pytest.raises(TypeError):  # a tuple holding an array: unhashable
                    hash(got)
            else:
                assert (got is want) or np.array_equal(got, want), (kw, name)
        for f in dataclasses.fields(npoint.Estimate):
            if f.name not in FAST_FIELDS:
                assert getattr(est, f.name) == f.default, f.name
        assert repr(npoint.Estimate(**{f.name: getattr(est, f.name)
                                       for f in dataclasses.fields(est)})) == repr(est)
    plain = npoint.solve(sc.f1, sc.f2)
    big_endian = sc.f1.astype(">f8")
    for a, b in ((sc.f1.tolist(), sc.f2), (big_endian, sc.f2),
                 (sc.f1, sc.f2.view(_Subclass)),
                 (sc.f1.astype(np.float32), sc.f2)):
        other = npoint.solve(a, b)
        assert tuple(vars(other)) == FAST_FIELDS
        if np.asarray(a).dtype != np.float32:
            assert np.array_equal(other.R, plain.R) and other.cost == plain.cost


def test_binding_estimate_refuses_what_it_cannot_take():
    """Engine.estimate1 takes only float64 (N, 3) ndarrays of one shape (None otherwise: the
    caller checks), returns the scalars of an input error, and its result types are checked
    when they are set."""
    import time

    from npoint.estimate import FAST_FIELDS, Estimate, PendingCertificate

    eng = core.engine()
    sc = npoint.make_scene(20, 0.5, seed=0)
    args = (None, None, None, core.DEFAULT.settings, True, 0, 5e-3, npoint.Route.FAST, 0.0)
    for a, b in ((sc.f1, sc.f2[:19]), (sc.f1.tolist(), sc.f2), (sc.f1[:, :2], sc.f2[:, :2]),
                 (sc.f1.astype(np.float32), sc.f2), (sc.f1.astype(">f8"), sc.f2),
                 (sc.f1.ravel(), sc.f2.ravel()), (sc.f1.view(_Subclass), sc.f2)):
        assert eng.estimate1(a, b, *args) is None
    bad = sc.f1.copy()
    bad[4] = 0.0
    s = eng.estimate1(bad, sc.f2, *args)
    assert type(s) is tuple and s[core.COL["error"]] == 2 and s[core.COL["error_row"]] == 4
    with pytest.raises(ValueError, match="f1 row 4 is a zero vector"):
        npoint.solve(bad, sc.f2)
    with pytest.raises(TypeError, match="float64 arrays of one shape"):  # unchecked arrays
        npoint.solver._run_core(sc.f1.tolist(), sc.f2, None, None, True, core.DEFAULT, 5e-3,
                                npoint.Route.FAST, 0.0)
    fresh = core.engine.__wrapped__()
    with pytest.raises(ValueError, match="13 fields"):
        fresh.set_result(Estimate, PendingCertificate, time.perf_counter, list(FAST_FIELDS[:-1]))
    with pytest.raises(ValueError, match="tuple subclass"):
        fresh.set_result(Estimate, dict, time.perf_counter, list(FAST_FIELDS))


def test_solve_errors_are_the_same_on_the_plain_and_the_checked_path():
    """A bad problem gives the same error whether npoint.solve sends it straight to the
    binding (default settings) or checks it in Python first (any non-default setting)."""
    sc = npoint.make_scene(20, 0.5, seed=1)
    nan = sc.f2.copy()
    nan[7, 1] = np.nan
    cases = [(sc.f1[:5], sc.f2[:5]), (sc.f1, nan), (sc.f1, sc.f2[:10]), (sc.f1[:, :2], sc.f2),
             (sc.f1 * 1j, sc.f2), (sc.f1.ravel(), sc.f2), ("abc", sc.f2), (None, sc.f2),
             (sc.f1, None)]
    for a, b in cases:
        errors = []
        for kw in ({}, {"tol_rel": npoint.solver.TOL_REL * 1.0}):
            with pytest.raises((TypeError, ValueError)) as info:
                npoint.solve(a, b, **kw)
            errors.append((type(info.value), str(info.value)))
        assert errors[0] == errors[1], errors


def test_solve_from_several_python_threads_equals_serial():
    """npoint.solve releases the GIL in the core: concurrent calls from threads give the
    serial results (nothing of one call leaks into another)."""
    from concurrent.futures import ThreadPoolExecutor

    scenes = [npoint.make_scene(60 + 7 * k, 0.5, seed=k) for k in range(16)]
    serial = [npoint.solve(s.f1, s.f2) for s in scenes]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda s: npoint.solve(s.f1, s.f2), scenes * 3))
    for k, est in enumerate(threaded):
        ref = serial[k % len(scenes)]
        assert est.n_points == ref.n_points and np.array_equal(est.R, ref.R)
        assert est.cost == ref.cost and est.certificate == ref.certificate


def test_core_output_arrays_are_plain_owned_numpy_arrays():
    """The core makes its output arrays with NumPy's C API: C-contiguous, owning and writeable
    arrays of the right dtype and shape, independent between calls."""
    from npoint import core

    sc = npoint.make_scene(30, 0.5, seed=0)
    R, t, E, lam, _ = core.run_one(sc.f1, sc.f2, None)
    R2, *_ = core.run_one(sc.f1, sc.f2, None)
    for a, shape in ((R, (3, 3)), (t, (3,)), (E, (3, 3)), (lam, (23,))):
        assert type(a) is np.ndarray and a.dtype == np.float64 and a.shape == shape
        assert a.flags.c_contiguous and a.flags.owndata and a.flags.writeable
    assert np.allclose(E, np.cross(np.eye(3), t) @ R, atol=1e-15)  # [t]× R, row-major
    R2[0, 0] = 7.0
    assert R[0, 0] != 7.0
    res = npoint.solve_robust(sc.f1, sc.f2, seed=0)
    assert res.inliers.dtype == np.bool_ and res.inliers.shape == (30,)
    assert res.inliers.flags.c_contiguous and res.inliers.flags.writeable


def test_any_memory_layout_and_float_dtype_give_the_same_solve():
    """as_pair passes float64 arrays through in any layout; the binding copies what is not
    C-contiguous (and other float dtypes are converted first): the same pose to the last bit."""
    sc = npoint.make_scene(40, 0.5, seed=6, fov_deg=60.0)
    ref = npoint.solve(sc.f1, sc.f2)
    wide = np.zeros((40, 6))
    wide[:, ::2] = sc.f1
    f32 = sc.f2.astype(np.float32)
    variants = [(np.asfortranarray(sc.f1), sc.f2), (wide[:, ::2], sc.f2),
                (sc.f1[::-1][::-1], np.asfortranarray(sc.f2))]
    for a, b in variants:
        assert not (a.flags.c_contiguous and b.flags.c_contiguous)
        e = npoint.solve(a, b)
        assert np.array_equal(e.R, ref.R) and e.cost == ref.cost and e.certified
    e32 = npoint.solve(sc.f1, f32)
    assert e32.certified and rot_err(e32.R, ref.R) < 1e-3  # bearings rounded to float32
    w = np.linspace(0.5, 2.0, 40)
    wide_w = np.zeros(80)
    wide_w[::2] = w
    weighted = npoint.solve(sc.f1, sc.f2, weights=w)
    strided = npoint.solve(wide[:, ::2], sc.f2, weights=wide_w[::2])
    assert np.array_equal(strided.R, weighted.R) and strided.cost == weighted.cost


def test_core_options_stay_picklable_after_use():
    """The native settings a CoreOptions caches are rebuilt after unpickling, never pickled."""
    import copy
    import pickle

    from npoint import core

    sc = npoint.make_scene(30, 0.5, seed=0)
    opts = core.CoreOptions(max_iter=50, max_newton=60)
    first = npoint.solve(sc.f1, sc.f2, options=opts)
    for clone, original in ((pickle.loads(pickle.dumps(opts)), opts), (copy.deepcopy(opts), opts),
                            (pickle.loads(pickle.dumps(core.DEFAULT)), core.DEFAULT)):
        assert clone == original
    again = npoint.solve(sc.f1, sc.f2, options=pickle.loads(pickle.dumps(opts)))
    assert again.certificate == first.certificate and again.certified


def test_solve_many_weights_and_workers():
    scs = [npoint.make_scene(40, 1.0, seed=s) for s in range(6)]
    rng = np.random.default_rng(3)
    ws = [rng.integers(0, 3, 40).astype(float) + (np.arange(40) < 10) for _ in scs]
    res = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], weights=ws, workers=2,
                            chunk=2)
    for sc, w, r in zip(scs, ws, res, strict=True):
        e = npoint.solve(sc.f1, sc.f2, weights=w)
        assert rot_err(e.R, r.R) < 1e-7


def test_solve_many_bad_input():
    sc = npoint.make_scene(20, 0.5, seed=0)
    with pytest.raises(ValueError, match="problem 1: need at least 8"):
        npoint.solve_many([sc.f1, sc.f1[:5]], [sc.f2, sc.f2[:5]])
    with pytest.raises(ValueError, match="f1s has 2 problems, f2s has 1"):
        npoint.solve_many([sc.f1, sc.f1], [sc.f2])


def test_solve_many_on_a_local_dask_cluster():
    distributed = pytest.importorskip("distributed")
    scs = [npoint.make_scene(50, 0.5, seed=s) for s in range(8)]
    with distributed.Client(n_workers=2, threads_per_worker=1, processes=True,
                            dashboard_address=None) as client:
        res = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], chunk=3,
                                executor=client.get_executor())
    for sc, r in zip(scs, res, strict=True):
        assert rot_err(npoint.solve(sc.f1, sc.f2).R, r.R) < 1e-7


def test_batch_result_arrays_items_and_threads():
    scs = [npoint.make_scene(60, 0.5, seed=s) for s in range(7)]
    f1s = np.stack([s.f1 for s in scs])  # a (B, N, 3) array works as well as a list
    f2s = np.stack([s.f2 for s in scs])
    one = npoint.solve_many(f1s, f2s)
    two = npoint.solve_many(list(f1s), list(f2s), workers=2, chunk=3)
    assert len(one) == len(two) == 7 and "7 problems" in repr(one)
    for i in range(7):
        assert np.array_equal(one.R[i], one[i].R) and one.cost[i] == one[i].cost
        assert one.certified[i] == one[i].certified and one.path[i] == one[i].path
        assert rot_err(one[i].R, two[i].R) < 1e-12  # threads do not change the arithmetic
        assert rot_err(one[i].R, scs[i].R) < 0.5
    assert one[-1] is one[6] and [e.cost for e in one[2:4]] == [one[2].cost, one[3].cost]
    with pytest.raises(IndexError):
        one[7]


def test_solve_many_names_the_bad_problem():
    sc = npoint.make_scene(20, 0.5, seed=0)
    bad = sc.f1.copy()
    bad[4] = np.nan
    with pytest.raises(ValueError, match=r"f1s\[2\] row 4 contains NaN"):
        npoint.solve_many([sc.f1, sc.f1, bad], [sc.f2] * 3)
    with pytest.raises(ValueError, match=r"weights must have shape \(20,\)"):
        npoint.solve_many([sc.f1, sc.f1], [sc.f2, sc.f2], weights=[np.ones(20), np.ones(19)])
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        npoint.solve_many([sc.f1], [sc.f2], workers=0)
    with pytest.raises(ValueError, match="no problems"):
        npoint.solve_many([], [])
    with pytest.raises(ValueError, match=r"shape \(B, N, 3\)"):
        npoint.solve_many(np.zeros((2, 20, 4)), np.zeros((2, 20, 4)))
    with pytest.raises(ValueError, match="problem 1: need at least 8 .* got 0"):
        npoint.solve_many([sc.f1, np.zeros((0, 3))], [sc.f2, np.zeros((0, 3))])
    w0 = np.ones(20)
    w0[3:] = 0.0
    with pytest.raises(ValueError, match="problem 0: need at least 8 .* got 3"):
        npoint.solve_many([sc.f1, sc.f1], [sc.f2, sc.f2], weights=[w0, np.ones(20)])


def test_solve_many_bad_rows_found_by_the_kernel():
    """Float input is normalised in the kernel; its row checks name the problem and row."""
    sc = npoint.make_scene(20, 0.5, seed=0)
    zero, inf = sc.f2.copy(), sc.f1.copy()
    zero[7] = 0.0
    inf[0, 1] = np.inf
    with pytest.raises(ValueError, match=r"f2s\[3\] row 7 is a zero vector"):
        npoint.solve_many([sc.f1] * 4, [sc.f2] * 3 + [zero], chunk=2)
    with pytest.raises(ValueError, match=r"f1s\[1\] row 0 contains NaN or inf"):
        npoint.solve_many([sc.f1, inf], [sc.f2, sc.f2])
    big = npoint.solve_many([sc.f1 * 1e200, sc.f1 * 1e-200], [sc.f2, sc.f2])
    ref = npoint.solve(sc.f1, sc.f2)  # scaling rows changes nothing (overflow-safe norms)
    assert rot_err(big[0].R, ref.R) < 1e-12 and rot_err(big[1].R, ref.R) < 1e-12


def test_bad_init_is_a_clear_error():
    sc = npoint.make_scene(30, 0.5, seed=0)
    with pytest.raises(ValueError, match="not a rotation matrix"):
        npoint.solve(sc.f1, sc.f2, init=(np.diag([1.0, 1.0, -1.0]), sc.t))
    with pytest.raises(ValueError, match="init must be"):
        npoint.solve(sc.f1, sc.f2, init=(np.eye(3), np.zeros(3)))
    with pytest.raises(ValueError, match="shapes"):
        npoint.solve(sc.f1, sc.f2, init=(np.eye(2), sc.t))


def test_solve_many_from_several_python_threads():
    from concurrent.futures import ThreadPoolExecutor

    scs = [npoint.make_scene(40, 0.5, seed=s) for s in range(6)]
    ref = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs])
    with ThreadPoolExecutor(3) as ex:
        outs = list(ex.map(lambda _: npoint.solve_many([s.f1 for s in scs],
                                                       [s.f2 for s in scs], workers=2),
                           range(3)))
    for out in outs:
        assert np.allclose(out.R, ref.R, atol=1e-12) and out.certified.all()


def test_solve_many_with_initial_poses_equals_solve():
    """Per-problem starts (e.g. RANSAC poses); a bad start is an error naming the problem."""
    rng = np.random.default_rng(11)
    scs = [npoint.make_scene(40, 5.0, seed=s, fov_deg=60.0) for s in range(6)]
    init = [(random_rotation(rng), rng.normal(size=3)) if s % 2 else None for s in range(6)]
    res = npoint.solve_many([s.f1 for s in scs], [s.f2 for s in scs], init=init, chunk=4)
    for sc, pose, r in zip(scs, init, res, strict=True):
        e = npoint.solve(sc.f1, sc.f2, init=pose)
        assert r.certified == e.certified and r.cost == pytest.approx(e.cost, rel=1e-9)
        assert rot_err(e.R, r.R) < 1e-6
    with pytest.raises(ValueError, match=r"init\[1\]: .*not a rotation"):
        npoint.solve_many([scs[0].f1] * 2, [scs[0].f2] * 2, init=[None, (-np.eye(3), scs[0].t)])
    with pytest.raises(ValueError, match="init has 1 entries for 2 problems"):
        npoint.solve_many([scs[0].f1] * 2, [scs[0].f2] * 2, init=[None])
