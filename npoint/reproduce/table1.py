"""Table 1 (runtime of globally optimal methods, N = 100) and Table 2 (SDP sizes), §7.1.

Table 1: on the same seeded scenes (§7.2.1, N = 100, 0.5 px) every available globally
optimal solver runs once per scene, in a random order, serially on one pinned CPU: ours as
published (Algorithm 1, SDP of (11)) with each installed backend, ours as shipped (certified
fast path), SDP-Briales (:mod:`npoint.formulations_briales`, clarabel) and the solvers of
``nonmin-pose`` when installed. Hartley & Kahl's branch and bound and Chesi's LMI method are
not publicly available, so their rows carry the paper's numbers only.

Table 2: the sizes are read off the formulation objects themselves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import methods, report, runner, scenes

ROUTES = ("ours-sdp", "ours-sdp-sdpa", "ours-sdp-cvxpy", "ours-fast", "briales-sdp",
          "nonmin-zhao", "nonmin-c2p", "nonmin-c2p-fast", "nonmin-gsalguero")
FIELDS = ("seed", "method", "seconds", "sdp_seconds", "rot_err", "tran_err", "ok",
          "cost_ratio", "flag")
PAPER_TABLE1 = [
    {"method": "Hartley & Kahl [18]", "optimization": "BnB", "runtime": "> 7 s",
     "norm. runtime": "> 1000"},
    {"method": "Chesi [8]", "optimization": "LMI", "runtime": "1.15 s", "norm. runtime": "190"},
    {"method": "SDP-Briales [10]", "optimization": "SDP", "runtime": "1 s",
     "norm. runtime": "160"},
    {"method": "ours", "optimization": "SDP", "runtime": "6 ms", "norm. runtime": "1"},
]
_WARM: set[str] = set()


def _flag(p: methods.Pose) -> str:
    for k in ("certified", "rank_passed", "is_optimal"):
        if k in p.info:
            return f"{k}={int(bool(p.info[k]))}"
    return ""


def run_instance(task: dict) -> list[dict]:
    """All routes on one scene (N = 100, 0.5 px), in a random order drawn from the seed."""
    from ..geometry import essential
    from ..problem import data_matrix

    rs, _ = scenes.seeds(1, 0, task["seed"])
    sc = scenes.scene(rs, task["n"], 0.5, reading=task["reading"])
    ms = list(task["methods"])
    for m in ms:  # load solvers and compiled code before the first timed call
        if m not in _WARM:
            methods.by_name(m)(sc.f1, sc.f2)
            _WARM.add(m)
    poses = {m: methods.by_name(m)(sc.f1, sc.f2) for m in runner.interleaved(ms, task["seed"])}
    C = data_matrix(sc.f1, sc.f2)
    best = poses["ours-fast"].info.get("cost") if "ours-fast" in poses else None
    rows = []
    for m in task["methods"]:
        p = poses[m]
        er, et = methods.errors(sc.R, sc.t, p)
        ratio = ""
        if p.ok and best:
            e = essential(p.R, p.t).ravel()
            ratio = float(e @ C @ e) / best
        rows.append({"seed": task["seed"], "method": m, "seconds": p.seconds,
                     "sdp_seconds": p.info.get("sdp_seconds", ""), "rot_err": er,
                     "tran_err": et, "ok": int(p.ok), "cost_ratio": ratio, "flag": _flag(p)})
    return rows


def _tasks(opts) -> list[dict]:
    ms = [m for m in ROUTES if methods.available(m)]
    return [{"seed": s, "n": 100, "reading": opts.reading, "methods": ms}
            for s in range(runner.trials(TABLE1, opts))]


def summarise(rows: list[dict], base: str = "ours-sdp") -> list[dict]:
    out = []
    med = {m: float(np.median(report.floats(rs, "seconds")))
           for (m,), rs in report.group(rows, "method").items()}
    for (m,), rs in report.group(rows, "method").items():
        s = report.floats(rs, "seconds")
        cr = np.array([float(r["cost_ratio"]) for r in rs if r["cost_ratio"] != ""])
        flags = [r["flag"] for r in rs if r["flag"]]
        out.append({
            "method": m, "n": len(rs), "median_ms": 1e3 * float(np.median(s)),
            "p90_ms": 1e3 * float(np.percentile(s, 90)),
            f"norm_runtime_vs_{base}": med[m] / med[base] if base in med else float("nan"),
            "norm_runtime_vs_ours-fast": (med[m] / med["ours-fast"] if "ours-fast" in med
                                          else float("nan")),
            "median_rot_err": float(np.median(report.floats(rs, "rot_err"))),
            "reaches_optimum": float(np.mean(cr <= 1 + 1e-6)) if len(cr) else float("nan"),
            "own_flag_rate": (float(np.mean([f.endswith("=1") for f in flags])) if flags
                              else float("nan")),
            "flag": flags[0].split("=")[0] if flags else ""})
    return sorted(out, key=lambda r: r["median_ms"])


def _report(rows, out: Path, opts) -> list[Path]:
    summ = summarise(rows)
    paths = [runner.write_csv(out / "summary.csv", summ)]
    plt = report.pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    names = [s["method"] for s in summ]
    ax.barh(names, [s["median_ms"] for s in summ], color="C0")
    ax.set_xscale("log")
    ax.set_xlabel("median time per solve (ms), N = 100, one CPU")
    for y, s in enumerate(summ):
        ax.text(s["median_ms"], y, f" {s['median_ms']:.3g} ms", va="center", fontsize=6.5)
    ax.invert_yaxis()
    ax.set_title("Table 1: globally optimal solvers, same scenes, interleaved")
    paths.append(report.save(fig, out / "table1.png"))
    text = ["# Table 1 — runtime of globally optimal methods (N = 100)\n",
            "Paper (Intel i7 2.4 GHz, ours with SDPA in C++, SDP-Briales in Matlab):\n",
            report.markdown(PAPER_TABLE1),
            report.machine_line(out),
            f"\nOurs ({len(rows) // max(1, len(summ))} scenes, 0.5 px, one pinned CPU, "
            "methods interleaved per scene):\n",
            report.markdown(summ, ["method", "median_ms", "p90_ms", "norm_runtime_vs_ours-sdp",
                                   "norm_runtime_vs_ours-fast", "median_rot_err",
                                   "reaches_optimum", "flag", "own_flag_rate"])]
    paths.append(report.write_text(out / "report.md", "\n".join(text)))
    return paths


TABLE1 = runner.Item(
    name="table1", title="Table 1 — runtime of globally optimal methods, N = 100",
    fields=FIELDS, key=("seed",), tasks=_tasks, run=run_instance, report=_report,
    default_trials=100, timing=True, readings=scenes.READINGS)


# --- Table 2 ---------------------------------------------------------------------------------

PAPER_TABLE2 = {"briales": ("S^40", 820, 536), "zhao": ("S^12", 78, 7)}
T2_FIELDS = ("formulation", "equation", "domain", "variables", "constraints",
             "paper_domain", "paper_variables", "paper_constraints")


FORMULATIONS = ("briales", "zhao", "ert", "eg", "right", "both", "adjugate")


def run_size(task: dict) -> list[dict]:
    """The sizes of one formulation object."""
    from .. import formulations
    from ..formulations_briales import briales

    f = briales() if task["formulation"] == "briales" else formulations.get(task["formulation"])
    pd, pv, pc = PAPER_TABLE2.get(f.name, ("", "", ""))
    return [{"formulation": f.name, "equation": f.equation, "domain": f"S^{f.n}",
             "variables": f.sdp_variables, "constraints": f.m, "paper_domain": pd,
             "paper_variables": pv, "paper_constraints": pc}]


def _report2(rows, out: Path, opts) -> list[Path]:
    rows = sorted(rows, key=lambda r: FORMULATIONS.index(r["formulation"]))
    text = ["# Table 2 — SDP formulations (sizes from the formulation objects)\n",
            "Paper: SDP-Briales S^40, 820 variables, 536 constraints; ours S^12, 78, 7.\n",
            report.markdown(rows, list(T2_FIELDS))]
    return [runner.write_csv(out / "summary.csv", rows),
            report.write_text(out / "report.md", "\n".join(text))]


TABLE2 = runner.Item(
    name="table2", title="Table 2 — SDP formulation sizes", fields=T2_FIELDS,
    key=("formulation",), tasks=lambda o: [{"formulation": f} for f in FORMULATIONS],
    run=run_size, report=_report2, serial=True)
