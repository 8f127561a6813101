"""Table and picture of quality against time (:mod:`mrtpp.experiments.anytime`), from its records only.

The reference of an instance is its best-known largest route: the shortest of the registry's
best-known, the published value (literature instances) and every run of the study (``references``
holds the first two by problem hash; records without a problem hash use the study's runs alone).

- :func:`anytime_table`: one row per instance, solver and budget: the seeds' median, least and largest
  largest route, the median gaps to the lower bound and to the reference, the median solve time, and
  the runs that were not ``ok``.
- :func:`budget_table`: one row per instance and solver, the median gap to the reference at each budget.
- :func:`anytime_figure`: one panel per instance, gap to the reference against time on a log axis; each
  anytime solver is a line through its medians with the seeds' range shaded, each solver run beside
  them a point at its solve time with a dashed line across.
- :func:`write_anytime`: ``anytime.csv``, ``anytime.md`` (with the command, machine and load) and
  ``anytime.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from mrtpp.report.figures import new_figure, save_png
from mrtpp.report.plots import solver_colours

ANYTIME_COLUMNS = ["instance", "solver", "budget_s", "runs", "not_ok", "time_s_median", "largest_m_median",
                   "largest_m_min", "largest_m_max", "lb_m", "gap_pct_median", "gap_pct_min", "gap_pct_max",
                   "reference_m", "gap_ref_pct_median", "gap_ref_pct_min", "gap_ref_pct_max"]


def reference_per_instance(frame: pd.DataFrame, references: dict[str, float]) -> dict[str, float]:
    """Per instance, the shorter of its registry or published reference and the study's best ``ok`` run."""
    result = {}
    for instance, part in frame.groupby("instance", sort=True):
        ok = part.loc[part["status"] == "ok", "max_distance_m"]
        best = float(ok.min()) if len(ok) else math.inf
        hashes = part["problem_hash"].dropna().unique() if "problem_hash" in part else []
        known = min((references.get(h, math.inf) for h in hashes), default=math.inf)
        result[instance] = min(best, known)
    return result


def anytime_table(solves: list[dict], references: dict[str, float] | None = None) -> pd.DataFrame:
    """One row per instance, solver and budget (columns :data:`ANYTIME_COLUMNS`)."""
    if not solves:
        return pd.DataFrame(columns=ANYTIME_COLUMNS)
    frame = pd.DataFrame(solves)
    frame["budget_s"] = frame["budget_s"].astype(float)
    frame["gap_pct"] = 100.0 * (frame["max_distance_m"] / frame["lower_bound_m"] - 1.0)
    reference = reference_per_instance(frame, references or {})
    frame["reference_m"] = frame["instance"].map(reference)
    frame["gap_ref_pct"] = 100.0 * (frame["max_distance_m"] / frame["reference_m"] - 1.0)
    rows = []
    for (instance, solver, budget), part in frame.groupby(["instance", "solver", "budget_s"], dropna=False,
                                                          sort=True):
        rows.append({"instance": instance, "solver": solver, "budget_s": budget, "runs": len(part),
                     "not_ok": int((part["status"] != "ok").sum()),
                     "time_s_median": part["solve_time_s"].median(),
                     "largest_m_median": part["max_distance_m"].median(),
                     "largest_m_min": part["max_distance_m"].min(), "largest_m_max": part["max_distance_m"].max(),
                     "lb_m": part["lower_bound_m"].iloc[0], "gap_pct_median": part["gap_pct"].median(),
                     "gap_pct_min": part["gap_pct"].min(), "gap_pct_max": part["gap_pct"].max(),
                     "reference_m": part["reference_m"].iloc[0], "gap_ref_pct_median": part["gap_ref_pct"].median(),
                     "gap_ref_pct_min": part["gap_ref_pct"].min(), "gap_ref_pct_max": part["gap_ref_pct"].max()})
    return pd.DataFrame(rows, columns=ANYTIME_COLUMNS)


def budget_table(table: pd.DataFrame) -> str:
    """Markdown: per instance and solver, the median gap to the reference [%] at each budget (``-`` for a
    solver run beside the anytime ones, whose one run is in the budget's place of its solve time)."""
    budgets = sorted(b for b in table["budget_s"].dropna().unique())
    lines = ["| Instance | Solver | " + " | ".join(f"{b:g} s" for b in budgets) + " |",
             "|---|---|" + "---|" * len(budgets)]
    for (instance, solver), part in table.groupby(["instance", "solver"], sort=True):
        if part["budget_s"].isna().all():
            cells = [f"{part['gap_ref_pct_median'].iloc[0]:.2f} (in {part['time_s_median'].iloc[0]:.3g} s)"] + \
                ["" for _ in budgets[1:]]
        else:
            gaps = dict(zip(part["budget_s"], part["gap_ref_pct_median"]))
            cells = [f"{gaps[b]:.2f}" if b in gaps else "" for b in budgets]
        lines.append(f"| {instance} | `{solver}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def anytime_markdown(table: pd.DataFrame) -> str:
    """The table as markdown: budget ``-`` for the solvers run beside the anytime ones."""
    lines = ["| Instance | Solver | Budget [s] | Runs | Time [s] (median) | Largest route [m]: median (min - max) "
             "| Gap to LB [%] (median) | Gap to BK [%]: median (min - max) | Not ok |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in table.itertuples():
        budget = "-" if pd.isna(row.budget_s) else f"{row.budget_s:g}"
        lines.append(f"| {row.instance} | `{row.solver}` | {budget} | {row.runs} | {row.time_s_median:.3g} | "
                     f"{row.largest_m_median:.1f} ({row.largest_m_min:.1f} - {row.largest_m_max:.1f}) | "
                     f"{row.gap_pct_median:.2f} | {row.gap_ref_pct_median:.2f} ({row.gap_ref_pct_min:.2f} - "
                     f"{row.gap_ref_pct_max:.2f}) | {row.not_ok} |")
    return "\n".join(lines) + "\n"


def anytime_figure(table: pd.DataFrame, order: list[str] | None = None) -> Figure:
    """Gap to the reference against solve time, one panel per instance (see the module docstring), in
    ``order`` (default: sorted), four panels a row, the gap on a symmetric-log axis (linear below 0.1%)."""
    instances = [name for name in (order or []) if name in set(table["instance"])] or sorted(table["instance"].unique())
    colours = solver_colours(sorted(table["solver"].unique()))
    columns = min(len(instances), 4) or 1
    rows_n = max(1, math.ceil(len(instances) / columns))
    fig = new_figure(figsize=(4.2 * columns, 3.6 * rows_n + 0.8))
    axes = fig.subplots(rows_n, columns, squeeze=False)
    budgets = sorted(table["budget_s"].dropna().unique())
    handles = {}
    for ax, instance in zip(axes.flat, instances):
        part = table[table["instance"] == instance]
        for solver, rows in part.groupby("solver", sort=True):
            colour = colours[solver]
            if rows["budget_s"].isna().all():
                row = rows.iloc[0]
                handles[solver], = ax.plot([row.time_s_median], [row.gap_ref_pct_median], "o", color=colour,
                                           label=solver)
                ax.axhline(row.gap_ref_pct_median, color=colour, linestyle="--", linewidth=0.8)
                continue
            rows = rows.sort_values("time_s_median")
            handles[solver], = ax.plot(rows["time_s_median"], rows["gap_ref_pct_median"], "-o", color=colour,
                                       label=solver, markersize=4)
            ax.fill_between(rows["time_s_median"], rows["gap_ref_pct_min"], rows["gap_ref_pct_max"], color=colour,
                            alpha=0.15)
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_ylim(bottom=-0.02)
        ax.set_xlabel("solve time [s] (log)")
        ax.set_ylabel("gap to best-known [%]")
        ax.set_title(f"{instance} (best-known {part['reference_m'].iloc[0]:.6g})", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(instances):]:
        ax.set_visible(False)
    fig.suptitle("Quality against time: the median over the seeds of each solver's gap to the best-known "
                 "(shaded: least to largest), at budgets of " + ", ".join(f"{b:g}" for b in budgets) + " s; "
                 "a dot with a dashed line: one run without a budget", fontsize=11)
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=min(len(handles), 7), fontsize=10,
               frameon=False)
    height = 3.6 * rows_n + 0.8
    fig.tight_layout(rect=(0, 0.45 / height, 1, 1 - 0.35 / height))
    return fig


def write_anytime(results_dir: str | Path, solves: list[dict], provenance: dict, command: str,
                  references: dict[str, float] | None = None) -> list[Path]:
    """Write ``anytime.csv``, ``anytime.md`` and ``anytime.png`` under ``results_dir``; their paths.

    ``references``: best-known or published largest routes by problem hash (see the module docstring)."""
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    table = anytime_table(solves, references)
    csv, md, png = (results_dir / f"anytime.{ext}" for ext in ("csv", "md", "png"))
    pd.DataFrame(solves).drop(columns=["kind", "study"], errors="ignore").to_csv(csv, index=False)
    where = provenance.get("machine", {})
    loads = [tuple(round(x, 2) for x in r["load"]) for r in solves if r.get("load")]
    text = [f"# Quality against time\n", f"Command: `{command}`\n",
            f"Machine: {where.get('processor', '?')}, {where.get('cpus', '?')} CPUs ({where.get('node', '?')}); "
            f"versions {provenance.get('versions', {})}; {provenance.get('workers', '?')} solve(s) at a time; "
            f"failure limit {provenance.get('time_limit_s', '?')} s.\n",
            f"Load average (1, 5, 15 min) at the start: {tuple(round(x, 2) for x in provenance.get('load_start', ()))}"
            + (f"; at the end of the solves, from {min(loads)} to {max(loads)}.\n" if loads else ".\n"),
            "Every distance is recomputed from the routes by `mrtpp.core.problem.evaluate`. The gap to LB is the "
            "largest route over the lower bound of `mrtpp.core.bounds` (valid on non-metric matrices); the gap to BK "
            "is over the instance's best-known: the shortest of the registry's best-known, the published value "
            "(literature instances) and every run here.\n",
            "## Median gap to the best-known [%] by budget\n", budget_table(table),
            f"![quality against time]({png.name})\n", "## Every instance, solver and budget\n",
            anytime_markdown(table)]
    md.write_text("\n".join(text))
    save_png(anytime_figure(table, list(dict.fromkeys(r["instance"] for r in solves))), png, dpi=120)
    return [csv, md, png]
