"""Time npoint.solve(method="sdp") per backend (Algorithm 1). Not a test.

Median and p90 wall time per call at N = 100 and 1000 on the paper's scene (§7.2.1, 0.5 px),
the SDP solver's own reported time inside it, and ratios to the direct clarabel backend
measured in the same run. Writes a table to stdout and JSON to --out.

    python benchmarks/bench_solve.py --trials 50 --out results/bench_solve.json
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

ROUTES = [
    ("clarabel", {}),
    ("cvxpy", {"solver": "CLARABEL"}),
    ("cvxpy", {"solver": "SCS"}),
    ("sdpa", {}),
]


def bench(n: int, trials: int, backend: str, opts: dict, polish: bool) -> dict:
    scenes = [npoint.make_scene(n, 0.5, seed=s) for s in range(trials)]
    npoint.solve(scenes[0].f1, scenes[0].f2, method="sdp", backend=backend,
                 solver_options=opts)  # warm-up
    wall, inner, sdp = [], [], []
    for sc in scenes:
        t0 = time.perf_counter()
        est = npoint.solve(sc.f1, sc.f2, method="sdp", backend=backend, solver_options=opts,
                           polish=polish)
        wall.append(time.perf_counter() - t0)
        inner.append(est.timings["sdp_solver"])
        sdp.append(est.timings["sdp"])
    ms = lambda a, q: 1e3 * float(np.percentile(a, q))  # noqa: E731
    return {
        "n": n, "backend": backend, "options": opts, "polish": polish, "trials": trials,
        "median_ms": ms(wall, 50), "p90_ms": ms(wall, 90),
        "sdp_call_median_ms": ms(sdp, 50), "solver_reported_median_ms": ms(inner, 50),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--n", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--out", default="results/bench_solve.json")
    args = ap.parse_args()
    have = available_backends()
    rows = []
    for n in args.n:
        for backend, opts in ROUTES:
            if backend not in have:
                continue
            if backend == "cvxpy":
                from npoint.sdp.cvxpy_backend import installed_sdp_solvers

                if opts["solver"] not in installed_sdp_solvers():
                    continue
            trials = args.trials if not opts.get("solver") == "SCS" else max(5, args.trials // 5)
            for polish in (True, False) if backend == "clarabel" else (True,):
                rows.append(bench(n, trials, backend, opts, polish))
    for n in args.n:
        base = next(r for r in rows if r["n"] == n and r["backend"] == "clarabel" and r["polish"])
        for r in rows:
            if r["n"] == n:
                r["ratio_to_clarabel"] = r["median_ms"] / base["median_ms"]
    print(f"{'N':>5} {'route':<22} {'polish':>6} {'median ms':>10} {'p90 ms':>8} "
          f"{'SDP call':>9} {'solver':>8} {'ratio':>6}")
    for r in rows:
        route = r["backend"] + (f"/{r['options']['solver']}" if r["options"] else "")
        print(f"{r['n']:>5} {route:<22} {str(r['polish']):>6} {r['median_ms']:>10.3f} "
              f"{r['p90_ms']:>8.3f} {r['sdp_call_median_ms']:>9.3f} "
              f"{r['solver_reported_median_ms']:>8.3f} {r['ratio_to_clarabel']:>6.2f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "python": platform.python_version(),
                               "rows": rows}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
