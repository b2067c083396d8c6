"""Where the time of one certified solve goes: stage timers of the C++ core. Not a test.

Writes the paper's scenes (§7.2.1, 0.5 px) and the adjugate constants of ``npoint.core.engine``
to a temporary directory, compiles ``benchmarks/stages/stage_timers.cpp`` against
``src/npoint_core`` with the flags of the extension (CMakeLists.txt), and runs it pinned to one
core: mean µs per stage of ``solve_one`` (src/npoint_core/pipeline.hpp), and the whole of it.

    python benchmarks/stage_timers.py            # N = 100 at 360° and 60°, N = 1000 at 360°
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import npoint
from npoint import _core, core

ROOT = Path(__file__).resolve().parents[1]
FLAGS = ["-std=c++17", "-O3", "-ffp-contract=off", "-fno-fast-math",
         "-DEIGEN_GEMM_TO_COEFFBASED_THRESHOLD=48"]  # as in CMakeLists.txt


def _eigen_include() -> str:
    for p in sys.path:
        d = Path(p) / "cmeel.prefix" / "include" / "eigen3"
        if d.is_dir():
            return str(d)
    if Path("/usr/include/eigen3").is_dir():
        return "/usr/include/eigen3"
    raise SystemExit("Eigen not found (pip install cmeel-eigen, or apt-get install libeigen3-dev)")


def _dump_constants(out: Path) -> int:
    captured = {}
    real = _core.make_engine

    def spy(*args):
        captured["args"] = args
        return real(*args)

    core.engine.cache_clear()
    core._core.make_engine = spy
    try:
        core.engine()
    finally:
        core._core.make_engine = real
        core.engine.cache_clear()
    names = ("P9", "NZ", "We", "Wa", "Me", "Ma", "Ap", "Apinv", "A", "b")
    for name, arr in zip(names, captured["args"][:10], strict=True):
        np.ascontiguousarray(arr, dtype=np.float64).tofile(out / f"{name}.bin")
    np.array([captured["args"][10]], dtype=np.float64).tofile(out / "feasible_norm2.bin")
    return int(captured["args"][1].shape[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=50, help="scenes per cell")
    ap.add_argument("--repeats", type=int, default=200, help="passes over the scenes")
    args = ap.parse_args()
    cxx = os.environ.get("CXX", "c++")
    if shutil.which(cxx) is None:
        raise SystemExit(f"no C++ compiler ({cxx})")
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        k = _dump_constants(d)
        exe = d / "stage_timers"
        subprocess.run([cxx, *FLAGS, "-I", str(ROOT / "src"), "-I", _eigen_include(),
                        str(ROOT / "benchmarks" / "stages" / "stage_timers.cpp"),
                        str(ROOT / "src" / "linalg.cpp"), "-o", str(exe), "-lpthread"],
                       check=True)
        for n, fov in ((100, 360.0), (100, 60.0), (1000, 360.0)):
            scenes = [npoint.make_scene(n, 0.5, seed=s, fov_deg=fov) for s in range(args.problems)]
            np.concatenate([np.concatenate([s.f1, s.f2]).ravel() for s in scenes]).tofile(
                d / "problems.bin")
            pin = ["taskset", "-c", "1"] if shutil.which("taskset") else []
            print(f"\nN = {n}, {fov:g}°, {args.problems} scenes × {args.repeats}")
            subprocess.run([*pin, str(exe), str(d), str(n), str(args.problems), str(k),
                            str(args.repeats)], check=True)


if __name__ == "__main__":
    main()
