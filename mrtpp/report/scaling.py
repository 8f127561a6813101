"""Tables and the log-log picture of the scaling study (:mod:`mrtpp.experiments.scaling`), from its records only.

- :func:`scaling_table`: one row per size and solver (OVS matrices): solve time, largest route, gaps to
  the lower bound and to the best known (the least feasible largest route of the study for that draw),
  the solver process's peak memory, and the size's matrix build times and peaks for both planners.
- :func:`comparison_table`: per instance and solver, the largest route on the exact lengths of the
  OVS-planned and of the exact-planned solution, and their difference in percent.
- :func:`scaling_figure`: solve time against tasks on log-log axes, one line per solver (the matrix
  builders dashed), each with its fitted growth exponent in the legend.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from mrtpp.experiments.scaling import growth_exponent
from mrtpp.report.figures import new_figure, save_png

SIZE_COLUMNS = ["ovs_build_s", "exact_build_s", "ovs_build_peak_rss_mb", "exact_build_peak_rss_mb", "problem_time_s",
                "problem_peak_rss_mb"]
"""Per-size columns repeated on each of its rows: matrix build times (s) and peaks (MiB), the problem and
lower-bound set-up (s) and the coordinator's peak during it (MiB)."""
SCALING_COLUMNS = ["tasks", "robots", "instance", "matrices", "solver", "status", "time_s_mean", "dist_km_mean",
                   "lb_km", "gap_pct_mean", "best_known_km", "gap_best_known_pct_mean", "solve_peak_rss_mb",
                   "coordinator_rss_mb", *SIZE_COLUMNS, "note"]


def _matrix_columns(records: list[dict]) -> dict[str, dict]:
    sizes: dict[str, dict] = {}
    for r in records:
        if r.get("kind") == "matrix":
            size = sizes.setdefault(r["instance"], {})
            size[f"{r['planner']}_build_s"] = r["build_time_s"]
            size[f"{r['planner']}_build_peak_rss_mb"] = r["peak_rss_mb"]
        elif r.get("kind") == "problem":
            size = sizes.setdefault(r["instance"], {})
            size["problem_time_s"], size["problem_peak_rss_mb"] = r["problem_time_s"], r.get("problem_peak_rss_mb")
    return sizes


def _note(record: dict) -> str:
    """Why a row is not ``ok``, in one short line."""
    if record["status"] == "ok":
        return ""
    if record.get("reason"):
        return f"not run: {record['reason']}"
    text = (record.get("violations") or [None])[0] or record.get("error") or record["status"]
    return text.splitlines()[0][:100]


def scaling_table(solves: list[dict], records: list[dict]) -> pd.DataFrame:
    """One row per size and solver (columns :data:`SCALING_COLUMNS`): the OVS-matrix solves, and the
    exact-matrix ones at a size that has no OVS solves (its OVS matrices were not built)."""
    with_ovs = {r["instance"] for r in solves if r["matrices"] == "ovs"}
    ovs = [r for r in solves if r["matrices"] == "ovs" or r["instance"] not in with_ovs]
    best: dict[str, float] = {}
    for r in ovs:
        if r["status"] == "ok":
            best[r["instance"]] = min(best.get(r["instance"], math.inf), r["max_distance_m"])
    bounds = {r["instance"]: r["lower_bound_m"] for r in records if r.get("kind") == "problem"}
    sizes = _matrix_columns(records)
    rows = []
    for r in ovs:
        answered = r["status"] != "skipped"
        dist_m = r["max_distance_m"] if answered else math.nan
        lb_m = bounds.get(r["instance"], math.nan)
        bk_m = best.get(r["instance"], math.nan)
        rows.append({
            "tasks": r["tasks"], "robots": r["robots"], "instance": r["instance"], "matrices": r["matrices"],
            "solver": r["solver"],
            "status": r["status"], "time_s_mean": r["solve_time_s"] if answered else math.nan,
            "dist_km_mean": dist_m / 1000, "lb_km": lb_m / 1000,
            "gap_pct_mean": 100 * (dist_m / lb_m - 1), "best_known_km": bk_m / 1000,
            "gap_best_known_pct_mean": 100 * (dist_m / bk_m - 1),
            "solve_peak_rss_mb": r.get("solve_peak_rss_mb", math.nan) if answered else math.nan,
            "coordinator_rss_mb": r.get("coordinator_rss_mb", math.nan) if answered else math.nan,
            **{key: sizes.get(r["instance"], {}).get(key) for key in SIZE_COLUMNS},
            "note": _note(r),
        })
    table = pd.DataFrame(rows, columns=SCALING_COLUMNS)
    return table.sort_values(["tasks", "solver"], kind="stable").reset_index(drop=True)


def comparison_table(solves: list[dict]) -> pd.DataFrame:
    """Per instance and solver: both plans' largest routes on the exact lengths (km) and the difference."""
    pairs: dict[tuple, dict] = {}
    for r in solves:
        if r["status"] == "skipped" or r.get("exact_max_distance_m") is None:
            continue
        pairs.setdefault((r["tasks"], r["robots"], r["instance"], r["solver"]), {})[r["matrices"]] = r
    rows = []
    for (tasks, robots, instance, solver), both in pairs.items():
        if set(both) != {"ovs", "exact"}:
            continue
        ovs_km = both["ovs"]["exact_max_distance_m"] / 1000
        exact_km = both["exact"]["exact_max_distance_m"] / 1000
        rows.append({"instance": instance, "tasks": tasks, "robots": robots, "solver": solver,
                     "ovs_planned_km": ovs_km, "exact_planned_km": exact_km,
                     "difference_pct": 100 * (ovs_km / exact_km - 1),
                     "ovs_planned_on_ovs_km": both["ovs"]["max_distance_m"] / 1000,
                     "ovs_feasible_on_exact": both["ovs"]["exact_feasible"],
                     "exact_feasible": both["exact"]["exact_feasible"]})
    columns = ["instance", "tasks", "robots", "solver", "ovs_planned_km", "exact_planned_km", "difference_pct",
               "ovs_planned_on_ovs_km", "ovs_feasible_on_exact", "exact_feasible"]
    return pd.DataFrame(rows, columns=columns).sort_values(["tasks", "robots", "solver"]).reset_index(drop=True)


def compared_solvers(solves: list[dict], table1_solves: list[dict]) -> set[str]:
    """The solvers of the OVS-vs-exact comparison, as the records show them: every solver of the Table I
    comparison, and every one solved on both matrices of one size."""
    matrices: dict[tuple[str, str], set[str]] = {}
    for r in solves:
        matrices.setdefault((r["instance"], r["solver"]), set()).add(r["matrices"])
    return {r["solver"] for r in table1_solves} | {solver for (_, solver), used in matrices.items()
                                                  if used >= {"ovs", "exact"}}


def exponents(table: pd.DataFrame) -> dict[str, float]:
    """Fitted growth exponent of each solver's solve time over its ``ok`` sizes."""
    found = {}
    for solver, part in table.groupby("solver", sort=False):
        ok = part[part["status"] == "ok"]
        found[solver] = growth_exponent(ok["tasks"].to_numpy(float), ok["time_s_mean"].to_numpy(float))
    return found


def builder_times(records: list[dict]) -> pd.DataFrame:
    """Matrix build time, wall time and peak memory per size and planner."""
    rows = [{"instance": r["instance"], "tasks": r["tasks"], "robots": r["robots"], "planner": r["planner"],
             "n_pairs": r["n_pairs"], "build_time_s": r["build_time_s"], "wall_s": r["wall_s"],
             "pairs_per_s": r["n_pairs"] / r["build_time_s"],
             "matrices_mb": 8 * (r["tasks"] ** 2 + 2 * r["robots"] * r["tasks"]) / 2**20,
             "baseline_rss_mb": r["baseline_rss_mb"], "peak_rss_mb": r["peak_rss_mb"],
             "traced_peak_mb": r["traced_peak_mb"]}
            for r in records if r.get("kind") == "matrix"]
    return pd.DataFrame(rows).sort_values(["tasks", "planner"]).reset_index(drop=True)


def budgeted_solvers(solvers, budget_s: float | None) -> dict[str, float]:
    """The anytime solvers among ``solvers`` (their time is the search budget, not a growth), with it."""
    from mrtpp.core import registry
    from mrtpp.core.solver import declared

    if budget_s is None:
        return {}
    return {name: budget_s for name in solvers
            if name in registry.solvers and declared(registry.task_solver(name), "anytime")}


def scaling_figure(table: pd.DataFrame, builds: pd.DataFrame, title: str = "",
                   budgets: dict[str, float] | None = None) -> Figure:
    """Log-log solve time against tasks per solver, matrix builds dashed; exponents in the legend.

    ``budgets``: the anytime solvers and their search budget (s), labelled as such: their time is the
    budget until the set-up outgrows it, so a fitted exponent would say nothing about the method.
    """
    budgets = budgets or {}
    fig = new_figure(figsize=(8, 5.5))
    ax = fig.subplots()
    slopes = exponents(table)
    failures_at: dict[float, int] = {}  # failures drawn so far at each size: each is named, stacked below the last
    for solver, part in table.groupby("solver", sort=False):
        ok = part[part["status"] == "ok"]
        failed = part[part["status"].isin(["timeout", "crashed", "infeasible"])]
        if solver in budgets:
            label = f"{solver}: {budgets[solver]:g} s search budget"
        elif math.isfinite(slopes[solver]):
            label = f"{solver}: time ~ T^{slopes[solver]:.2f}"
        else:
            label = solver
        line, = ax.plot(ok["tasks"], ok["time_s_mean"], marker="o", label=label,
                        linestyle=":" if solver in budgets else "-")
        for tasks, time_s in zip(failed["tasks"], failed["time_s_mean"]):
            ax.scatter([tasks], [time_s], marker="X", s=70, color=line.get_color(), zorder=3)
            order = failures_at.get(tasks, 0)
            failures_at[tasks] = order + 1
            ax.annotate(solver, (tasks, time_s), xytext=(-8, -14 * order), textcoords="offset points",
                        ha="right", va="center", fontsize=7, color=line.get_color())
    for planner, part in builds.groupby("planner", sort=False):
        slope = growth_exponent(part["tasks"].to_numpy(float), part["build_time_s"].to_numpy(float))
        ax.plot(part["tasks"], part["build_time_s"], linestyle="--", marker="s", color="0.4" if planner == "ovs"
                else "0.7", label=f"{planner} matrices: time ~ T^{slope:.2f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("tasks (robots = tasks / 10)")
    ax.set_ylabel("time [s]")
    ax.set_title(title or "Solve time against size (x: the run failed; larger sizes skipped)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def markdown(frame: pd.DataFrame, digits: dict[str, int] | None = None) -> str:
    """A plain markdown table of ``frame`` (numbers rounded per column, NaN as an empty cell)."""
    digits = digits or {}
    header = "| " + " | ".join(frame.columns) + " |"
    lines = [header, "|" + "---|" * len(frame.columns)]
    for row in frame.itertuples(index=False):
        cells = []
        for column, value in zip(frame.columns, row):
            if isinstance(value, float):
                cells.append("" if not np.isfinite(value) else f"{value:.{digits.get(column, 3)}g}"
                             if column not in digits else f"{value:.{digits[column]}f}")
            else:
                cells.append("" if value is None else str(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def largest_handled(table: pd.DataFrame) -> dict[str, str]:
    """The largest instance each solver solved ``ok`` within its limit."""
    ok = table[table["status"] == "ok"].sort_values("tasks")
    return {solver: part["instance"].iloc[-1] for solver, part in ok.groupby("solver", sort=False)}


def write_scaling(results_dir, records: list[dict], solves: list[dict], table1_solves: list[dict],
                  provenance: dict, command: str, notes: tuple[str, ...] = ()) -> list:
    """``scaling.csv/.md/.png`` and ``matrices-ovs-vs-exact.csv/.md`` in ``results_dir``.

    ``notes``: paragraphs placed under the provenance of both markdown files (how the run went).
    """
    from pathlib import Path

    results_dir = Path(results_dir)
    table = scaling_table(solves, records)
    builds = builder_times(records)
    comparison = pd.concat([comparison_table(table1_solves).assign(draws="Table I trial 0"),
                            comparison_table(solves).assign(draws="scaling")], ignore_index=True)
    written = []
    table.to_csv(results_dir / "scaling.csv", index=False)
    fig = scaling_figure(table, builds, budgets=budgeted_solvers(table["solver"].unique(),
                                                                 provenance.get("budget_s")))
    save_png(fig, results_dir / "scaling.png", dpi=150)
    comparison.to_csv(results_dir / "matrices-ovs-vs-exact.csv", index=False)
    written += [results_dir / "scaling.csv", results_dir / "scaling.png", results_dir / "matrices-ovs-vs-exact.csv"]
    machine = provenance.get("machine", {})
    origin = (f"Command: `{command}`. Machine: {machine.get('processor')}, {machine.get('cpus')} cores, "
              f"{machine.get('system')} {machine.get('machine')}, Python {provenance.get('versions', {}).get('python')}"
              f". One draw (trial 0) per size; failure limit {provenance.get('time_limit_s'):g} s, anytime budget "
              f"{provenance.get('budget_s'):g} s, one solve at a time, matrices with {provenance.get('workers')} "
              f"worker process(es).")
    slopes = exponents(table)
    handled = largest_handled(table)
    budgets = budgeted_solvers(table["solver"].unique(), provenance.get("budget_s"))
    summary = pd.DataFrame([{"solver": solver,
                             "growth_exponent": math.nan if solver in budgets else slopes.get(solver, math.nan),
                             "search_budget_s": budgets.get(solver, math.nan), "largest_ok": handled.get(solver, "")}
                            for solver in table["solver"].unique()])
    shown = table.drop(columns=SIZE_COLUMNS)
    text = "\n\n".join([
        f"# Scaling study: {' to '.join(dict.fromkeys(table.sort_values('tasks')['instance'].iloc[[0, -1]]))} "
        "on the large map", origin, *notes,
        "## Solves\n\n" + markdown(shown, {"time_s_mean": 4, "dist_km_mean": 2, "lb_km": 2, "gap_pct_mean": 2,
                                                "best_known_km": 2, "gap_best_known_pct_mean": 2,
                                                "solve_peak_rss_mb": 0, "coordinator_rss_mb": 0}),
        "Gaps in %: to the lower bound (`mrtpp.core.bounds.lower_bound_m`) and to the best known (the least feasible "
        "largest route of this study for the draw). A solver whose run is not ok is not run at larger sizes "
        "(`skipped`). Solve peak: peak resident memory of the solver's process, which starts as a fork of the "
        "coordinator and so includes what the coordinator held then (`coordinator_rss_mb`). An anytime solver "
        "(a search budget in the growth table) takes its budget until its set-up outgrows it: no growth "
        "exponent is fitted to it.",
        "## Growth of the solve time (least-squares slope over the ok sizes)\n\n"
        + markdown(summary, {"growth_exponent": 2}),
        "## Matrix builds\n\n" + markdown(builds, {"build_time_s": 2, "wall_s": 2, "pairs_per_s": 0,
                                                       "matrices_mb": 1, "baseline_rss_mb": 0, "peak_rss_mb": 0,
                                                       "traced_peak_mb": 0}),
        "Build time: the pairs alone (planner construction excluded, loading numba's compiled kernels included: "
        "seconds, most of it at the small sizes); wall: with the construction. matrices: the three float64 "
        "matrices, `8 (T^2 + 2 R T)` bytes, which is also the size of the cache file. Peak: resident peak of a "
        "fresh process doing only this build (`VmHWM`; baseline: the same process before it); traced: the peak of "
        "what Python and NumPy allocated (numba's own buffers are not traced).",
        "Problem and lower-bound set-up per size, in the coordinator (s; its peak resident memory during the "
        "set-up, MiB, where recorded): " + ", ".join(
            f"{r['instance']} {r['problem_time_s']:.1f}"
            + (f" ({r['problem_peak_rss_mb']:.0f} MiB)" if r.get("problem_peak_rss_mb") else "")
            for r in records if r.get("kind") == "problem"),
        "![scaling](scaling.png)",
    ])
    (results_dir / "scaling.md").write_text(text + "\n")
    compared = compared_solvers(solves, table1_solves)
    compare_text = "\n\n".join([
        "# OVS or exact matrices: what OVS's longer paths cost the task plan", origin, *notes,
        "Each solver planned on the OVS matrices and on the exact (visibility-graph) matrices of the same draw; "
        "both plans are evaluated on the exact lengths, the distance the robots really drive. Difference: how "
        "much longer the largest route of the OVS-planned solution is.",
        markdown(comparison, {"ovs_planned_km": 3, "exact_planned_km": 3, "difference_pct": 2,
                              "ovs_planned_on_ovs_km": 3}),
        "Pairs left out because one of the two runs has no answer: " + ("; ".join(
            f"{r['instance']} {r['solver']} on {r['matrices']} ({_note(r)})"
            for r in table1_solves + solves
            if r["status"] not in ("ok", "infeasible", "skipped") and r["solver"] in compared) or "none") + ".",
    ])
    (results_dir / "matrices-ovs-vs-exact.md").write_text(compare_text + "\n")
    written += [results_dir / "scaling.md", results_dir / "matrices-ovs-vs-exact.md"]
    return written
