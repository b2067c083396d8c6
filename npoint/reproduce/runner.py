"""Running one reproduction item: tasks in parallel processes, resumable CSV, re-plotting.

An :class:`Item` describes an experiment of §7: how to list its tasks (one seeded scene or
one image pair each), the top-level function that runs one task and returns CSV rows (one
per method, all methods on the same instance — interleaved), and how to summarise the rows
into tables and figures. :func:`run` appends each finished task's rows to
``OUT/ITEM/results.csv`` (flushed), skips tasks whose key is already there (resume), shows
progress on stderr, and then (or with ``plot_only``) writes the summary and figures.

Timing items run serially in a fresh child process pinned to one CPU (as ``taskset -c``)
with one BLAS/OpenMP thread (``OMP_NUM_THREADS=1`` …), so that no solver's thread pool
competes with the timed calls; the methods are timed interleaved on the same instances, and
``machine.json`` records the CPU, the affinity and the load average of the run.
"""

from __future__ import annotations

import csv
import os
import shutil
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path


def interleaved(names: list[str], seed: int) -> list[str]:
    """``names`` in a random order drawn from ``seed``: a new permutation per instance. A fixed
    or rotating order has each method always follow the same one, and a method that follows
    one sharing its code finds that code in the caches (docs/notes/speed.md, "The interleave
    order was biased").

    Parameters
    ----------
    names : list of str
        The methods.
    seed : int
        The instance's seed (the order is reproducible).

    Returns
    -------
    list of str
    """
    import numpy as np

    rng = np.random.default_rng([seed, 0x1E7])  # a stream of its own, not the scene's
    return [names[i] for i in rng.permutation(len(names))]


@dataclass
class Options:
    """Command-line settings shared by every item."""

    trials: int | None = None
    workers: int = 2
    out: Path = Path("results/reproduce")
    plot_only: bool = False
    figures: Path | None = None
    data: Path | None = None
    reading: str = "default"
    progress: bool = True
    levels: tuple[float, ...] | None = None
    """Run only these levels of the item's grid (noise, N, length, outlier ratio)."""

    def item_dir(self, name: str) -> Path:
        suffix = "" if self.reading == "default" else f"-{self.reading}"
        return Path(self.out) / f"{name}{suffix}"


@dataclass(frozen=True)
class Item:
    """One table or figure of §7."""

    name: str
    title: str
    fields: tuple[str, ...]
    key: tuple[str, ...]
    tasks: Callable[[Options], list[dict]]
    run: Callable[[dict], list[dict]]
    report: Callable[[list[dict], Path, Options], list[Path]]
    default_trials: int = 1
    timing: bool = False
    """Run serially on one pinned CPU (the item measures time)."""
    serial: bool = False
    """Run serially in this process (too cheap for worker start-up to pay off)."""
    readings: tuple[str, ...] = ("default",)
    needs: tuple[str, ...] = field(default=())
    """Python modules the item cannot run without (it is skipped with a message)."""


def _key(row: dict, key: tuple[str, ...]) -> tuple[str, ...]:
    out = []
    for k in key:
        v = row[k]
        try:
            out.append(f"{float(v):.6g}")
        except (TypeError, ValueError):
            out.append(str(v))
    return tuple(out)


def load_rows(path: Path, fields: tuple[str, ...]) -> list[dict]:
    """Rows of a results CSV; a row cut short by an interrupted run is dropped."""
    if not path.exists():
        return []
    with path.open(newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if all(r.get(f) is not None for f in fields)]
    return rows


TIMED_ENV = {"NPOINT_REPRODUCE_TIMED": "1", "OMP_NUM_THREADS": "1",
             "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


def _pin_to_last_cpu() -> None:  # runs in the child before exec
    if hasattr(os, "sched_getaffinity"):
        try:
            os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
        except OSError:
            pass


def _execute_timed_child(item: Item, opts: Options, path: Path) -> None:
    """Run a timing item in a fresh, pinned, single-threaded child process."""
    import json
    import subprocess

    spec = {"item": item.name, "trials": opts.trials, "out": str(opts.out),
            "data": None if opts.data is None else str(opts.data), "reading": opts.reading,
            "progress": opts.progress, "levels": opts.levels}
    env = {**os.environ, **TIMED_ENV}
    proc = subprocess.run([sys.executable, "-m", "npoint.reproduce.timed", json.dumps(spec)],
                          env=env, preexec_fn=_pin_to_last_cpu)
    if proc.returncode != 0:
        raise RuntimeError(f"{item.name}: the timing process failed (exit {proc.returncode})")


class _Progress:
    def __init__(self, name: str, total: int, enabled: bool):
        self.name, self.total, self.enabled = name, total, enabled
        self.t0 = self.last = time.perf_counter()
        self.done = 0

    def step(self) -> None:
        self.done += 1
        now = time.perf_counter()
        if self.enabled and (now - self.last > 0.5 or self.done == self.total):
            self.last = now
            el = now - self.t0
            eta = el / self.done * (self.total - self.done)
            sys.stderr.write(f"\r  {self.name}: {self.done}/{self.total} tasks  "
                             f"{el:7.1f} s  ETA {eta:7.1f} s ")
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.total:
            sys.stderr.write("\n")


def _missing(item: Item) -> list[str]:
    import importlib.util

    return [m for m in item.needs if importlib.util.find_spec(m) is None]


def run(item: Item, opts: Options) -> list[Path]:
    """Run (or resume) ``item`` and write its summary and figures; returns written paths."""
    if opts.reading not in item.readings:
        raise ValueError(f"{item.name} has no reading {opts.reading!r}; choose one of "
                         f"{', '.join(item.readings)}")
    missing = _missing(item)
    if missing:
        print(f"{item.name}: skipped ({', '.join(missing)} not installed)")
        return []
    out = opts.item_dir(item.name)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.csv"
    if not opts.plot_only:
        _execute(item, opts, path)
    rows = load_rows(path, item.fields)
    if not rows:
        if opts.plot_only:
            raise ValueError(f"{path}: no results to plot (run without --plot-only first)")
        print(f"{item.name}: no results (nothing to run here)")
        return []
    written = item.report(rows, out, opts)
    if opts.figures is not None:
        opts.figures.mkdir(parents=True, exist_ok=True)
        for p in list(written):
            if p.suffix == ".png":
                suffix = "" if opts.reading == "default" else f"-{opts.reading}"
                dst = opts.figures / f"{p.stem}{suffix}{p.suffix}"
                shutil.copyfile(p, dst)
                written.append(dst)
    return written


def _execute(item: Item, opts: Options, path: Path) -> None:
    if item.timing and os.environ.get("NPOINT_REPRODUCE_TIMED") != "1":
        _execute_timed_child(item, opts, path)
        return
    tasks = item.tasks(opts)
    done = {_key(r, item.key) for r in load_rows(path, item.fields)}
    todo = [t for t in tasks if _key(t, item.key) not in done]
    if opts.progress:
        print(f"{item.name}: {len(todo)} of {len(tasks)} tasks to run -> {path}"
              + (f" (serial, timing: CPU {sorted(os.sched_getaffinity(0))}, one BLAS thread)"
                 if item.timing and hasattr(os, "sched_getaffinity") else
                 " (serial, timing)" if item.timing else
                 " (serial)" if item.serial or opts.workers <= 1 else
                 f" ({opts.workers} worker processes)"), file=sys.stderr)
    if not todo:
        return
    new = not path.exists() or path.stat().st_size == 0
    prog = _Progress(item.name, len(todo), opts.progress)
    if item.timing:
        _machine_note(path.parent / "machine.json", "start")
    with path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(item.fields), extrasaction="ignore")
        if new:
            w.writeheader()

        def emit(rows):
            w.writerows(rows)
            fh.flush()
            prog.step()

        if item.timing or item.serial or opts.workers <= 1:
            for t in todo:
                emit(item.run(t))
        else:
            with ProcessPoolExecutor(max_workers=opts.workers) as ex:
                futs = [ex.submit(item.run, t) for t in todo]
                for f in as_completed(futs):
                    emit(f.result())
    prog.close()
    if item.timing:
        _machine_note(path.parent / "machine.json", "end")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor()


def _machine_note(path: Path, when: str) -> None:
    """Record where and under which load a timing run happened (the machine may be shared)."""
    import json
    import platform

    d = json.loads(path.read_text()) if path.exists() else {}
    d.setdefault("runs", [])
    if when == "start":
        d["runs"].append({"machine": platform.platform(), "processor": _cpu_model(),
                          "cpus": os.cpu_count(),
                          "affinity": sorted(os.sched_getaffinity(0))
                          if hasattr(os, "sched_getaffinity") else None,
                          "threads": {k: os.environ.get(k) for k in TIMED_ENV},
                          "loadavg_start": os.getloadavg() if hasattr(os, "getloadavg") else None,
                          "started": time.strftime("%Y-%m-%d %H:%M:%S")})
    elif d["runs"]:
        d["runs"][-1]["loadavg_end"] = os.getloadavg() if hasattr(os, "getloadavg") else None
        d["runs"][-1]["ended"] = time.strftime("%Y-%m-%d %H:%M:%S")
    path.write_text(json.dumps(d, indent=1) + "\n")


def levels(grid, opts: Options) -> list[tuple[int, float]]:
    """(index, level) of the item's grid, restricted to ``opts.levels`` when given; the
    index keeps seeds independent of the restriction."""
    pairs = list(enumerate(grid))
    if opts.levels is None:
        return pairs
    out = [(i, g) for i, g in pairs if any(abs(float(g) - v) <= 1e-9 for v in opts.levels)]
    bad = [v for v in opts.levels if not any(abs(float(g) - v) <= 1e-9 for g in grid)]
    if bad:
        raise ValueError(f"--levels {bad[0]:g} is not in this item's grid "
                         f"({', '.join(f'{g:g}' for g in grid)})")
    return out


def trials(item: Item, opts: Options) -> int:
    """``--trials`` if given, else the item's full setting."""
    k = item.default_trials if opts.trials is None else int(opts.trials)
    if k < 1:
        raise ValueError(f"--trials must be >= 1, got {k}")
    return k


def write_csv(path: Path, rows: list[dict]) -> Path:
    """A summary table as CSV (the columns of the first row)."""
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path
