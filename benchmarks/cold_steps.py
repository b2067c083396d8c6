"""The steps of one ``npoint.solve`` call with cold and with warm caches. Not a test.

Each step is timed alone right after an 8 MB buffer walk (which evicts the L2 cache: "cold")
and right after itself ("warm"), medians over the paper's scenes (§7.2.1, 0.5 px, N = 100,
360°), one core. The steps are those the default call made before the binding built the
Estimate (``as_pair``, ``Engine.solve1`` through ``core.run_one``, ``PendingCertificate``,
``estimate_from_scalars``) and what it makes now (``Engine.estimate1``), next to the whole
``npoint.solve`` and the reads a caller does; a no-op Python call is the floor. See
docs/notes/speed.md ("This stop").

    python benchmarks/cold_steps.py [--scenes 200]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import npoint
from npoint import core, problem, solver
from npoint.status import Route


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=200)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(1, os.cpu_count() - 1)})
    buf = np.zeros(1 << 20)  # 8 MB

    scenes = [npoint.make_scene(100, 0.5, seed=s) for s in range(args.scenes)]
    scenes = [(np.ascontiguousarray(s.f1), np.ascontiguousarray(s.f2)) for s in scenes]
    eng, st = core.engine(), core.DEFAULT.settings
    R, t, E, lam, s = eng.solve1(*scenes[0], None, None, None, st, True, 0)
    est0 = npoint.solve(*scenes[0])

    def noop():
        pass

    steps = {
        "a no-op Python call": lambda f1, f2: noop(),
        "as_pair": lambda f1, f2: problem.as_pair(f1, f2, None),
        "Engine.solve1 (via core.run_one)": lambda f1, f2: core.run_one(f1, f2, None),
        "PendingCertificate((…))": lambda f1, f2: core.PendingCertificate((s[16] > 0, s, lam)),
        "estimate_from_scalars": lambda f1, f2: solver.estimate_from_scalars(
            R, t, E, s, 100, None, 5e-3, {"total": 0.0}, Route.FAST),
        "reading est.R, est.t, est.certified": lambda f1, f2: (est0.R, est0.t, est0.certified),
        "Engine.estimate1 (what solve calls)": lambda f1, f2: eng.estimate1(
            f1, f2, None, None, None, st, True, 0, 5e-3, Route.FAST, 0.0),
        "the whole npoint.solve": lambda f1, f2: npoint.solve(f1, f2),
    }
    cold = {k: [] for k in steps}
    warm = {k: [] for k in steps}
    for f1, f2 in scenes:
        for k, fn in steps.items():
            np.add(buf, 1.0, out=buf)
            t0 = time.perf_counter()
            fn(f1, f2)
            cold[k].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            fn(f1, f2)
            warm[k].append(time.perf_counter() - t0)
    print(f"\n| step (N = 100, 360°, {args.scenes} scenes) | cold µs | warm µs |\n|---|---|---|")
    for k in steps:
        print(f"| {k} | {1e6 * np.median(cold[k]):.1f} | {1e6 * np.median(warm[k]):.1f} |")


if __name__ == "__main__":
    main()
