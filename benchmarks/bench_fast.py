"""The certified fast path against SDP routes and peers, in one run (issue: speed). Not a test.

Same instances for every route: the paper's scene (§7.2.1), 0.5 px, N = 100 and 1000, fields
of view 360° and 60°. Per route: median and p90 wall time per call, the fraction of calls
whose returned pose is certified (npoint's own certificate for npoint routes; the peer's own
`is_optimal` flag for nonmin-pose, which is a rank test), and ratios to the fastest peer.
Then batch throughput of ``solve_many`` for B = 10 … 10000 (N = 100).

    python benchmarks/bench_fast.py --trials 100 --out results/bench_fast.json
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import npoint
from npoint.sdp import available_backends


def _routes():
    routes = {
        "npoint fast (default)": lambda f1, f2: _np(npoint.solve(f1, f2)),
        "npoint sdp zhao/clarabel": lambda f1, f2: _np(npoint.solve(f1, f2, method="sdp")),
        "npoint sdp adjugate/clarabel": lambda f1, f2: _np(
            npoint.solve(f1, f2, method="sdp", formulation="adjugate", certify=True)),
    }
    if "sdpa" in available_backends():
        routes["npoint sdp zhao/sdpa-python"] = lambda f1, f2: _np(
            npoint.solve(f1, f2, method="sdp", backend="sdpa"))
    try:
        from nonmin_pose import C2P, C2PFast, EssentialGSalguero, EssentialZhao

        for name, cls in (("nonmin-pose Zhao", EssentialZhao), ("nonmin-pose C2P", C2P),
                          ("nonmin-pose C2P-fast", C2PFast),
                          ("nonmin-pose G-Salguero", EssentialGSalguero)):
            solver = cls()
            routes[name] = (lambda s: lambda f1, f2: _peer(s(f1.T.copy(), f2.T.copy())))(solver)
    except ImportError:
        pass
    return routes


def _np(est):
    return est.R, est.t, est.certified if est.certificate else est.rank_test.passed


def _peer(sol):
    return np.asarray(sol["R01"]), np.ravel(sol["t01"]), bool(sol["is_optimal"])


def bench_routes(trials: int) -> list[dict]:
    rows = []
    routes = _routes()
    for n in (100, 1000):
        for fov in (360.0, 60.0):
            scenes = [npoint.make_scene(n, 0.5, seed=s, fov_deg=fov) for s in range(trials)]
            for name, fn in routes.items():
                fn(scenes[0].f1, scenes[0].f2)  # warm-up
                times, cert, err = [], [], []
                for sc in scenes:
                    t0 = time.perf_counter()
                    R, t, ok = fn(sc.f1, sc.f2)
                    times.append(time.perf_counter() - t0)
                    cert.append(ok)
                    err.append(npoint.rotation_error_deg(sc.R, R))
                rows.append({"n": n, "fov": fov, "route": name, "trials": trials,
                             "median_ms": 1e3 * float(np.median(times)),
                             "p90_ms": 1e3 * float(np.percentile(times, 90)),
                             "certified_fraction": float(np.mean(cert)),
                             "median_rot_err_deg": float(np.median(err))})
            peers = [r for r in rows if r["n"] == n and r["fov"] == fov
                     and not r["route"].startswith("npoint fast")]
            fastest = min(r["median_ms"] for r in peers)
            for r in rows:
                if r["n"] == n and r["fov"] == fov:
                    r["ratio_to_fastest_peer"] = r["median_ms"] / fastest
    return rows


def bench_batch(sizes) -> list[dict]:
    """Problems per second of ``solve_many`` (N = 100, paper scene), 1 and 2 threads; the
    median of 5 runs (3 for B ≥ 10000). The clock includes validation, the kernel, the
    verdicts and any escalation; per-problem ``Estimate`` objects are built on access."""
    out = []
    pool = [npoint.make_scene(100, 0.5, seed=s) for s in range(max(sizes))]
    for workers in (1, 2):  # load the serial and the threaded kernel
        npoint.solve_many([pool[0].f1] * 4, [pool[0].f2] * 4, workers=workers)
    for B in sizes:
        f1s, f2s = [s.f1 for s in pool[:B]], [s.f2 for s in pool[:B]]
        for workers in (1, 2):
            dts = []
            for _ in range(3 if B >= 10000 else 5):
                t0 = time.perf_counter()
                res = npoint.solve_many(f1s, f2s, workers=workers)
                dts.append(time.perf_counter() - t0)
            dt = float(np.median(dts))
            out.append({"B": B, "workers": workers, "seconds": dt, "problems_per_s": B / dt,
                        "certified_fraction": float(np.mean(res.certified)),
                        "batched_fraction": float(np.mean([p == "fast-batch"
                                                           for p in res.path]))})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--batch", type=int, nargs="+", default=[10, 100, 1000, 10000])
    ap.add_argument("--out", default="results/bench_fast.json")
    args = ap.parse_args()
    rows = bench_routes(args.trials)
    print(f"{'N':>5} {'fov':>4} {'route':<30} {'median ms':>9} {'p90 ms':>8} {'certified':>9} "
          f"{'ratio':>6}")
    for r in rows:
        print(f"{r['n']:>5} {r['fov']:>4.0f} {r['route']:<30} {r['median_ms']:>9.3f} "
              f"{r['p90_ms']:>8.3f} {r['certified_fraction']:>9.0%} "
              f"{r['ratio_to_fastest_peer']:>6.2f}")
    batch = bench_batch(args.batch)
    print(f"\n{'B':>6} {'threads':>7} {'problems/s':>11} {'certified':>9} {'batched':>8}")
    for b in batch:
        print(f"{b['B']:>6} {b['workers']:>7} {b['problems_per_s']:>11.0f} "
              f"{b['certified_fraction']:>9.1%} {b['batched_fraction']:>8.1%}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "routes": rows, "batch": batch},
                              indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
