"""The hypothesis stage (``_core.ransac``: LO-MSAC with the 5-, 7- or 8-point solver) against
PoseLib 2.0.5 and OpenCV on the same instances (not a test).

Groups: synthetic pinhole scenes (``npoint.make_scene``: 0.5 px noise, focal 800, FoV
alternating 60° / 90°) with N = 2000 at 10 % outliers and N = 4400 at 45 % outliers, and the
real pairs of ``shared/data/strecha`` (skipped when absent). Threshold 1 px: θ = 1 / focal on
the Sampson error on the sphere for npoint, 1 / focal in normalised image coordinates for
PoseLib (``max_epipolar_error``) and OpenCV. PoseLib runs with its default options
(success_prob 0.9999, 1000–100000 iterations, bundle refinement), OpenCV's findEssentialMat
with its defaults (RANSAC, prob 0.999, 1000 iterations) and recoverPose, both through
:mod:`npoint.baselines`; npoint with the defaults of ``_core.ransac`` unless ``--npoint``
options say otherwise.

Every instance runs every method ``--reps`` times, interleaved (in a random order, a new
seeded permutation per repetition: a rotating order has each method always follow the same
one, docs/notes/speed.md); a method's time on an instance is the median of its repetitions.
Per group the table gives: successes (ε_rot ≤ 1° and ε_tran ≤ 5°, the issue's failure test
on real pairs), strict successes (≤ 0.15° and ≤ 0.5°, §7.4.1), median errors, median time,
and the ratio to PoseLib's median time in the same run.

    python benchmarks/bench_ransac.py --scenes 10 --reps 3 [--json results/bench_ransac.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import npoint
from npoint import _core, io
from npoint.baselines import estimate

HERE = Path(__file__).resolve()
STRECHA_CANDIDATES = [p / "shared" / "data" / "strecha" for p in HERE.parents[1:4]]


def npoint_method(solver: str, options: dict):
    def run(f1, f2, theta, focal, seed):
        t0 = time.perf_counter()
        r = _core.ransac(f1, f2, theta, seed=seed, solver=solver, **options)
        dt = time.perf_counter() - t0
        return r["R"], r["t"], dt, int(r["iterations"])
    return run


def baseline_method(name: str, confidence: float):
    def run(f1, f2, theta, focal, seed):
        try:
            b = estimate(f1, f2, method=name, threshold_px=theta * focal, focal=focal,
                         confidence=confidence, seed=seed)
        except ValueError:
            return None, None, float("nan"), 0
        return b.R, b.t, b.time, 0
    return run


def instances(args):
    """(group, name, f1, f2, R, t, theta, focal) for every instance of the run."""
    out = []
    for n, frac in ((2000, 0.10), (4400, 0.45)):
        group = f"synthetic N={n}, {int(round(100 * frac))} % outliers"
        for s in range(args.scenes):
            fov = 60.0 if s % 2 == 0 else 90.0
            sc = npoint.make_scene(n, 0.5, seed=1000 + s, outlier_fraction=frac, fov_deg=fov)
            out.append((group, f"{n}/{frac}/{s}", sc.f1, sc.f2, sc.R, sc.t, 1 / 800, 800.0))
    strecha = Path(args.strecha) if args.strecha else next(
        (p for p in STRECHA_CANDIDATES if p.is_dir()), None)
    if strecha is not None and strecha.is_dir():
        for path in sorted(strecha.glob("*.npz")):
            c = io.load(path)
            focal = float(np.load(path)["K1"][0, 0])
            out.append(("strecha (real pairs)", path.stem, c.f1, c.f2, c.R_gt, c.t_gt,
                        1.0 / focal, focal))
    else:
        print("strecha data not found: real pairs skipped", file=sys.stderr)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=10, help="synthetic scenes per group")
    ap.add_argument("--reps", type=int, default=3, help="timed repetitions per instance")
    ap.add_argument("--strecha", default=None, help="folder of the Strecha pairs")
    ap.add_argument("--solvers", default="5pt,7pt,8pt")
    ap.add_argument("--npoint", default="{}",
                    help='JSON options for _core.ransac, e.g. \'{"confidence": 0.9999}\'')
    ap.add_argument("--no-opencv", action="store_true")
    ap.add_argument("--json", default=None, help="write per-instance results here")
    args = ap.parse_args(argv)

    options = json.loads(args.npoint)
    methods = {f"npoint-{s}": npoint_method(s, options) for s in args.solvers.split(",")}
    methods["poselib"] = baseline_method("poselib", 0.9999)
    if not args.no_opencv:
        methods["opencv-5pt"] = baseline_method("opencv-5pt", 0.999)
    names = list(methods)

    rows = []
    rng = np.random.default_rng(0)  # the order of the methods: a new permutation per repetition
    insts = instances(args)
    for k, (group, name, f1, f2, R, t, theta, focal) in enumerate(insts):
        times = {m: [] for m in names}
        result = {}
        for _ in range(args.reps):
            for m in (names[i] for i in rng.permutation(len(names))):
                R_est, t_est, dt, iters = methods[m](f1, f2, theta, focal, seed=k)
                times[m].append(dt)
                result[m] = (R_est, t_est, iters)
        for m in names:
            R_est, t_est, iters = result[m]
            ok = R_est is not None
            er = npoint.rotation_error_deg(R, R_est) if ok else 180.0
            et = npoint.translation_error_deg(t, t_est) if ok else 180.0
            rows.append(dict(group=group, instance=name, method=m, rot_err=er, tran_err=et,
                             seconds=float(np.median(times[m])), iterations=iters))
        print(f"[{k + 1}/{len(insts)}] {name}", file=sys.stderr, flush=True)

    for group in dict.fromkeys(r["group"] for r in rows):
        g = [r for r in rows if r["group"] == group]
        n = len({r["instance"] for r in g})
        t_ref = np.median([r["seconds"] for r in g if r["method"] == "poselib"])
        print(f"\n### {group} ({n} instances, {args.reps} reps, interleaved)\n")
        print("| method | success (1°/5°) | strict (0.15°/0.5°) | median ε_rot ° | "
              "median ε_tran ° | median time ms | time / PoseLib | median iterations |")
        print("|---|---|---|---|---|---|---|---|")
        for m in names:
            a = [r for r in g if r["method"] == m]
            er = np.array([r["rot_err"] for r in a])
            et = np.array([r["tran_err"] for r in a])
            tm = np.median([r["seconds"] for r in a])
            ok = int(((er <= 1.0) & (et <= 5.0)).sum())
            strict = int(((er <= 0.15) & (et <= 0.5)).sum())
            it = np.median([r["iterations"] for r in a]) if m.startswith("npoint") else "–"
            print(f"| {m} | {ok}/{n} | {strict}/{n} | {np.median(er):.3f} | {np.median(et):.3f} "
                  f"| {1e3 * tm:.2f} | {tm / t_ref:.2f} | {it} |")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
