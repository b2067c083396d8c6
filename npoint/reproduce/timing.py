"""§7.1: time per solve of the N-point method, split into the SDP and the rest, per backend.

The paper: "The SDPA solver was adopted ... The number of point correspondences is fixed to
100. The SDP optimization takes about 5 ms ... about 1 ms for other procedures ... In
summary, the runtime of our method is about 6 ms." Here Algorithm 1 as published
(SDP of (11), no polishing) runs with each installed backend, and the shipped fast path
for reference, interleaved on the same scenes in a random order, serially on one pinned CPU.
"SDP" is the backend call (building its input, solving, reading X); "rest" is everything else inside
:func:`npoint.solve` — C, rounding (Eq. (20)), decomposition, diagnostics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import methods, report, runner, scenes

ROUTES = ("ours-sdp", "ours-sdp-sdpa", "ours-sdp-cvxpy", "ours-fast")
FIELDS = ("seed", "method", "seconds", "sdp_seconds", "solver_seconds", "rest_seconds", "ok")
_WARM: set[str] = set()


def run_instance(task: dict) -> list[dict]:
    rs, _ = scenes.seeds(71, 0, task["seed"])
    sc = scenes.scene(rs, task["n"], 0.5, reading=task["reading"])
    ms = list(task["methods"])
    for m in ms:
        if m not in _WARM:
            methods.by_name(m)(sc.f1, sc.f2)
            _WARM.add(m)
    poses = {m: methods.by_name(m)(sc.f1, sc.f2) for m in runner.interleaved(ms, task["seed"])}
    rows = []
    for m in ms:
        p = poses[m]
        rows.append({"seed": task["seed"], "method": m, "seconds": p.seconds,
                     "sdp_seconds": p.info.get("sdp_seconds", ""),
                     "solver_seconds": p.info.get("solver_seconds", ""),
                     "rest_seconds": p.info.get("rest_seconds", ""), "ok": int(p.ok)})
    return rows


def _tasks(opts) -> list[dict]:
    ms = [m for m in ROUTES if methods.available(m)]
    return [{"seed": s, "n": 100, "reading": opts.reading, "methods": ms}
            for s in range(runner.trials(TIMING, opts))]


def _med_ms(rs, key) -> float:
    v = [float(r[key]) for r in rs if r[key] != ""]
    return 1e3 * float(np.median(v)) if v else float("nan")


def summarise(rows: list[dict]) -> list[dict]:
    out = []
    for (m,), rs in report.group(rows, "method").items():
        out.append({"method": m, "n": len(rs), "total_ms": _med_ms(rs, "seconds"),
                    "sdp_ms": _med_ms(rs, "sdp_seconds"),
                    "inside_solver_ms": _med_ms(rs, "solver_seconds"),
                    "rest_ms": _med_ms(rs, "rest_seconds"),
                    "p90_total_ms": 1e3 * float(np.percentile(report.floats(rs, "seconds"), 90))})
    return sorted(out, key=lambda r: r["total_ms"])


def _report(rows, out: Path, opts) -> list[Path]:
    summ = summarise(rows)
    paths = [runner.write_csv(out / "summary.csv", summ)]
    plt = report.pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 2.8))
    names = [s["method"] for s in summ]
    sdp = np.nan_to_num([s["sdp_ms"] for s in summ])
    rest = [s["total_ms"] - d for s, d in zip(summ, sdp, strict=True)]
    ax.barh(names, sdp, color="C0", label="SDP (backend call)")
    ax.barh(names, rest, left=sdp, color="C1", label="the rest")
    ax.barh(["paper (SDPA)"], [5.0], color="C0", alpha=0.4)
    ax.barh(["paper (SDPA)"], [1.0], left=[5.0], color="C1", alpha=0.4)
    ax.set_xlabel("median ms per solve, N = 100 (one CPU)")
    ax.legend()
    ax.invert_yaxis()
    ax.set_title("§7.1: time per solve, SDP vs the rest")
    paths.append(report.save(fig, out / "timing.png"))
    text = ["# §7.1 — time per solve (N = 100)\n",
            "Paper: SDP ≈ 5 ms + rest ≈ 1 ms = ≈ 6 ms (SDPA, Intel i7 2.4 GHz).\n",
            report.machine_line(out),
            report.markdown(summ)]
    paths.append(report.write_text(out / "report.md", "\n".join(text)))
    return paths


TIMING = runner.Item(
    name="timing", title="§7.1 — time per solve, SDP and the rest, per backend",
    fields=FIELDS, key=("seed",), tasks=_tasks, run=run_instance, report=_report,
    default_trials=200, timing=True, readings=scenes.READINGS)
