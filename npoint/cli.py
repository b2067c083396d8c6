"""The ``npoint`` command: solve, synth, demo.

Errors in the input end the command with one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import sys

from . import formulations
from .sdp.base import BACKENDS


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_solver_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--formulation", default="zhao", choices=formulations.available(),
                   help="QCQP to relax: zhao = Eq. (11) (default), ert = Eq. (10), eg = Eq. (37)")
    p.add_argument("--backend", default="clarabel", choices=BACKENDS,
                   help="SDP solver (default clarabel)")
    p.add_argument("--no-polish", action="store_true",
                   help="paper-exact Algorithm 1: no local refinement of the rounded pose")


def _errors_vs_truth(est, R_gt, t_gt) -> str:
    from .geometry import rotation_error_deg, translation_error_deg

    return (f"error vs ground truth: ε_rot = {rotation_error_deg(R_gt, est.R):.4f}°, "
            f"ε_tran = {translation_error_deg(t_gt, est.t):.4f}°")


def cmd_solve(args) -> int:
    from . import io
    from .solver import solve

    K = io.parse_K(args.K) if args.K else None
    data = io.load(args.input, K=K)
    est = solve(data.f1, data.f2, data.weights, formulation=args.formulation,
                backend=args.backend, polish=not args.no_polish)
    print(f"input: {data.source} ({data.n} correspondences, {data.kind})")
    print(est.summary())
    if data.R_gt is not None and data.t_gt is not None:
        print(_errors_vs_truth(est, data.R_gt, data.t_gt))
    if args.json:
        est.to_json(args.json)
        print(f"wrote {args.json}")
    return 0


def _scene_from_args(args):
    from .synthetic import make_scene

    return make_scene(
        args.n, args.noise, seed=args.seed, outlier_fraction=args.outliers, fov_deg=args.fov,
        motion=args.motion, translation_length=args.translation,
    )


def cmd_synth(args) -> int:
    from . import io

    sc = _scene_from_args(args)
    io.save(args.output, sc.f1, sc.f2, R_gt=sc.R, t_gt=sc.t,
            extra=None if str(args.output).endswith(".csv") else {"outliers": sc.outliers})
    print(f"wrote {args.output}: {sc.n} correspondences, noise {args.noise} px, "
          f"{int(sc.outliers.sum())} outliers, seed {args.seed}")
    return 0


def cmd_demo(args) -> int:
    from .solver import solve

    sc = _scene_from_args(args)
    print(f"synthetic scene of §7.2.1: N = {sc.n}, noise {args.noise} px (focal 800 px), "
          f"seed {args.seed}")
    est = solve(sc.f1, sc.f2, formulation=args.formulation, backend=args.backend,
                polish=not args.no_polish)
    print(est.summary())
    print(_errors_vs_truth(est, sc.R, sc.t))
    return 0


def _add_scene_args(p, n=100, noise=0.5) -> None:
    p.add_argument("--n", type=int, default=n, help=f"number of correspondences (default {n})")
    p.add_argument("--noise", type=float, default=noise,
                   help=f"pixel noise std at focal 800 px (default {noise})")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--outliers", type=float, default=0.0, help="outlier fraction in [0, 1]")
    p.add_argument("--fov", type=float, default=360.0, help="field of view in degrees (360 = omni)")
    p.add_argument("--motion", default="random", choices=["random", "forward", "sideways"])
    p.add_argument("--translation", type=float, default=None,
                   help="translation length (default: uniform in (0, 2]; 0 = pure rotation)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="npoint", description="Certifiably optimal relative pose (Zhao, TPAMI 2020)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("solve", help="solve one problem from a file (.npz, .json, .csv)")
    s.add_argument("input", help="correspondences: f1,f2 bearings or x1,x2 pixels with K")
    s.add_argument("--K", help="intrinsics for pixel input: file with key K, or fx,fy,cx,cy")
    s.add_argument("--json", metavar="OUT", help="write the full Estimate as JSON")
    _add_solver_args(s)
    s.set_defaults(func=cmd_solve)

    y = sub.add_parser("synth", help="write a synthetic scene of §7.2.1 with ground truth")
    _add_scene_args(y)
    y.add_argument("-o", "--output", required=True, help="output file (.npz, .json or .csv)")
    y.set_defaults(func=cmd_synth)

    d = sub.add_parser("demo", help="synthesise the paper's default scene, solve, report")
    _add_scene_args(d)
    _add_solver_args(d)
    d.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    from .solver import SolverError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, OSError, SolverError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"npoint: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
