"""The certified fast path against its peers, in one run (issue 13's targets). Not a test.

Per call — same instances for every route, the routes interleaved on each instance in a
random order (seeded; a fixed or rotating order would have every route always follow the
same one, and the route that follows npoint's own SDP route finds npoint's code in the
caches), the process pinned to one core and BLAS/OpenMP single-threaded so no route is
helped or hurt by the other core: the paper's scene (§7.2.1), 0.5 px, N = 100 at 360° and 60°,
N = 1000 at 360°. Routes: ``npoint.solve`` (default: local solve + rigorous certificate),
PoseLib 2.0.5's linear 8-point (``relpose_8pt``: no refinement, no certificate), the paper's
own C++ (npt-pose, SDPA; when ``--npt-pose DIR`` holds the ctypes shim ``nptpose.py`` built as
docs/notes/speed.md says), nonmin-pose (``pip install -e .[peers]``) and, with ``--sdp``,
npoint's SDP routes. Reported: median and p90 per call, the fraction certified (npoint: its
rigorous certificate; nonmin-pose: its own rank test; PoseLib and npt-pose: none), the median
rotation error against the ground truth, and the ratio to PoseLib's 8-point. npoint.solve's
clock covers the call and reading ``est.R``, ``est.t``, ``est.certified``; the certificate's
dict is built on its first read, timed separately right after (row "first read of
est.certificate").

Then, unpinned: ``solve_many`` throughput for B = 10 000 (N = 100) with 1 and 2 threads; and
cold start in fresh processes: ``import npoint``, the first solve, and the whole
``npoint solve scene.npz`` command (median of 5), next to the same for PoseLib.

    python benchmarks/bench_fast.py --trials 200 --npt-pose DIR --out results/bench_fast.json
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import npoint  # noqa: E402

CELLS = ((100, 360.0), (100, 60.0), (1000, 360.0))
NPOINT = "npoint.solve (certified)"
FIRST_READ = "first read of est.certificate (after npoint.solve)"


def _routes(args) -> dict:
    routes = {NPOINT: lambda f1, f2: _fast(npoint.solve(f1, f2))}
    try:
        import poselib

        def pl8(f1, f2):
            # PoseLib: x2 = R x1 + t; ours: f1 = R f2 + t, so PoseLib's x1 is our f2
            poses = poselib.relpose_8pt(f2, f1)  # empty when no pose passes its cheirality check
            return (poses[0].R, poses[0].t, None) if poses else (None, None, None)
        routes["PoseLib relpose_8pt"] = pl8
    except ImportError:
        print("PoseLib not installed: no 8-point baseline (pip install -e .[baselines])")
    if args.light:
        return routes
    if args.npt_pose:
        sys.path.insert(0, str(Path(args.npt_pose).resolve()))
        import nptpose

        routes["npt-pose (paper's C++, SDPA)"] = lambda f1, f2: (*nptpose.solve(f1, f2), None)
    try:
        from nonmin_pose import C2PFast, EssentialZhao

        for name, cls in (("nonmin-pose Zhao", EssentialZhao), ("nonmin-pose C2P-fast", C2PFast)):
            solver = cls()
            routes[name] = (lambda s: lambda f1, f2: _peer(s(f1.T.copy(), f2.T.copy())))(solver)
    except ImportError:
        print("nonmin-pose not installed: skipped (pip install -e .[peers])")
    if args.sdp:
        routes["npoint sdp zhao/clarabel"] = lambda f1, f2: _sdp(npoint.solve(f1, f2, method="sdp"))
    return routes


def _fast(est):
    return est.R, est.t, est.certified, est  # the estimate: its certificate is read afterwards


def _sdp(est):
    return est.R, est.t, est.rank_test.passed


def _peer(sol):
    return np.asarray(sol["R01"]), np.ravel(sol["t01"]), bool(sol["is_optimal"])


def bench_routes(args) -> list[dict]:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(1, os.cpu_count() - 1)})
    routes = _routes(args)
    names = list(routes)
    rng = np.random.default_rng(0)
    rows = []
    for n, fov in CELLS:
        scenes = [npoint.make_scene(n, 0.5, seed=s, fov_deg=fov) for s in range(args.trials)]
        scenes = [(np.ascontiguousarray(s.f1), np.ascontiguousarray(s.f2), s) for s in scenes]
        for fn in routes.values():
            fn(scenes[0][0], scenes[0][1])  # warm-up
        T = {k: [] for k in names}
        cert = {k: [] for k in names}
        err = {k: [] for k in names}
        first_read = []
        for f1, f2, sc in scenes:
            for j in rng.permutation(len(names)):
                name = names[j]
                t0 = time.perf_counter()
                R, t, ok, *est = routes[name](f1, f2)
                T[name].append(time.perf_counter() - t0)
                if est:
                    t0 = time.perf_counter()
                    c = est[0].certificate
                    first_read.append(time.perf_counter() - t0)
                    if c["certified"] is not ok:
                        raise RuntimeError("est.certified disagrees with est.certificate")
                cert[name].append(ok)
                err[name].append(180.0 if R is None else npoint.rotation_error_deg(sc.R, R))
        base = np.median(T["PoseLib relpose_8pt"]) if "PoseLib relpose_8pt" in T else np.nan
        for name in names:
            c = [x for x in cert[name] if x is not None]
            rows.append({"n": n, "fov": fov, "route": name, "trials": args.trials,
                         "median_ms": 1e3 * float(np.median(T[name])),
                         "p90_ms": 1e3 * float(np.percentile(T[name], 90)),
                         "certified_fraction": float(np.mean(c)) if c else None,
                         "median_rot_err_deg": float(np.median(err[name])),
                         "ratio_to_poselib_8pt": float(np.median(T[name]) / base)})
        rows.append({"n": n, "fov": fov, "route": FIRST_READ, "trials": args.trials,
                     "median_ms": 1e3 * float(np.median(first_read)),
                     "p90_ms": 1e3 * float(np.percentile(first_read, 90)),
                     "certified_fraction": None, "median_rot_err_deg": float("nan"),
                     "ratio_to_poselib_8pt": float(np.median(first_read) / base)})
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, set(range(os.cpu_count())))
    return rows


def bench_batch(B: int) -> list[dict]:
    """Problems per second of ``solve_many`` (N = 100, paper scene), median of 3 runs; the
    clock covers validation, the core, the verdicts and any escalation."""
    pool = [npoint.make_scene(100, 0.5, seed=s) for s in range(B)]
    f1s, f2s = [s.f1 for s in pool], [s.f2 for s in pool]
    out = []
    for workers in (1, 2):
        npoint.solve_many(f1s[:4], f2s[:4], workers=workers)
        dts = []
        for _ in range(3):
            t0 = time.perf_counter()
            res = npoint.solve_many(f1s, f2s, workers=workers)
            dts.append(time.perf_counter() - t0)
        dt = float(np.median(dts))
        out.append({"B": B, "workers": workers, "seconds": dt, "problems_per_s": B / dt,
                    "certified_fraction": float(np.mean(res.certified))})
    return out


_FIRST = """
import time
t0 = time.perf_counter()
import numpy as np
t1 = time.perf_counter()
{imp}
t2 = time.perf_counter()
d = np.load({path!r})
{call}
t3 = time.perf_counter()
{call}
t4 = time.perf_counter()
print(t2 - t1, t3 - t2, t4 - t3)
"""


def bench_cold(reps: int = 5) -> dict:
    """Fresh processes: import, first and second solve, and the whole CLI command."""
    tmp = Path(tempfile.mkdtemp())
    scene = tmp / "scene.npz"
    sc = npoint.make_scene(100, 0.5, seed=0)
    np.savez(scene, f1=sc.f1, f2=sc.f2)
    py = sys.executable
    variants = {
        "npoint": ("import npoint", "npoint.solve(d['f1'], d['f2'])"),
        "PoseLib 8-point": ("import poselib", "poselib.relpose_8pt(d['f2'], d['f1'])"),
    }
    out = {}
    for name, (imp, call) in variants.items():
        code = _FIRST.format(imp=imp, call=call, path=str(scene))
        vals = []
        for _ in range(reps):
            r = subprocess.run([py, "-c", code], capture_output=True, text=True, check=True)
            vals.append([float(x) for x in r.stdout.split()])
        v = np.median(np.array(vals), axis=0)
        out[name] = {"import_s": v[0], "first_call_s": v[1], "second_call_s": v[2]}
    cli = Path(py).with_name("npoint")
    for name, cmd in (("npoint solve scene.npz (whole process)", [str(cli), "solve", str(scene)]),
                      ("python -c 'import numpy, poselib; one 8-point' (whole process)",
                       [py, "-c", "import numpy as np, poselib; d = np.load(" + repr(str(scene))
                        + "); poselib.relpose_8pt(d['f2'], d['f1'])"])):
        dts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            subprocess.run(cmd, capture_output=True, check=True)
            dts.append(time.perf_counter() - t0)
        out[name] = {"wall_s": float(np.median(dts))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200, help="instances per cell")
    ap.add_argument("--batch", type=int, default=10000, help="B of the batch run")
    ap.add_argument("--npt-pose", default=os.environ.get("NPT_POSE_DIR"),
                    help="directory of the npt-pose ctypes shim (nptpose.py); "
                    "default $NPT_POSE_DIR")
    ap.add_argument("--sdp", action="store_true", help="also time npoint's SDP route")
    ap.add_argument("--light", action="store_true",
                    help="per call: npoint and PoseLib's 8-point only (no SDP peers evicting "
                    "the caches between calls)")
    ap.add_argument("--out", default="results/bench_fast.json")
    args = ap.parse_args()
    rows = bench_routes(args)
    print("\n| N | FoV | route | median ms | p90 ms | certified | median ε_rot (°) | "
          "ratio to PoseLib 8-pt |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        c = "–" if r["certified_fraction"] is None else f"{r['certified_fraction']:.1%}"
        e = "–" if np.isnan(r["median_rot_err_deg"]) else f"{r['median_rot_err_deg']:.4f}"
        print(f"| {r['n']} | {r['fov']:.0f}° | {r['route']} | {r['median_ms']:.4f} | "
              f"{r['p90_ms']:.4f} | {c} | {e} | "
              f"{r['ratio_to_poselib_8pt']:.2f} |")
    batch = bench_batch(args.batch)
    print("\n| B | threads | problems/s | certified |\n|---|---|---|---|")
    for b in batch:
        print(f"| {b['B']} | {b['workers']} | {b['problems_per_s']:.0f} | "
              f"{b['certified_fraction']:.1%} |")
    cold = bench_cold()
    print("\n| fresh process | import s | first call s | second call s | whole process s |")
    print("|---|---|---|---|---|")
    for name, v in cold.items():
        if "wall_s" in v:
            print(f"| {name} | | | | {v['wall_s']:.3f} |")
        else:
            print(f"| {name} | {v['import_s']:.4f} | {v['first_call_s']:.4f} | "
                  f"{v['second_call_s']:.5f} | |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "routes": rows, "batch": batch,
                               "cold": cold}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
