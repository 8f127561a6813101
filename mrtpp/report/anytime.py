"""Table and picture of quality against time (:mod:`mrtpp.bench.anytime`), from its records only.

- :func:`anytime_table`: one row per draw, solver and budget: the seeds' median, least and largest
  largest route and gap to the lower bound, the median solve time, and the runs that were not ``ok``.
- :func:`anytime_figure`: one panel per draw, gap to the lower bound against time on a log axis; each
  anytime solver is a line through its medians with the seeds' range shaded, each solver run beside
  them a point at its solve time with a dashed line across.
- :func:`write_anytime`: ``anytime.csv``, ``anytime.md`` (with the command, machine and load) and
  ``anytime.png``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from mrtpp.report.plots import solver_colours  # noqa: E402

ANYTIME_COLUMNS = ["instance", "solver", "budget_s", "runs", "not_ok", "time_s_median", "largest_m_median",
                   "largest_m_min", "largest_m_max", "lb_m", "gap_pct_median", "gap_pct_min", "gap_pct_max"]


def anytime_table(solves: list[dict]) -> pd.DataFrame:
    """One row per instance, solver and budget (columns :data:`ANYTIME_COLUMNS`)."""
    if not solves:
        return pd.DataFrame(columns=ANYTIME_COLUMNS)
    frame = pd.DataFrame(solves)
    frame["budget_s"] = frame["budget_s"].astype(float)
    frame["gap_pct"] = 100.0 * (frame["max_distance_m"] / frame["lower_bound_m"] - 1.0)
    rows = []
    for (instance, solver, budget), part in frame.groupby(["instance", "solver", "budget_s"], dropna=False,
                                                          sort=True):
        rows.append({"instance": instance, "solver": solver, "budget_s": budget, "runs": len(part),
                     "not_ok": int((part["status"] != "ok").sum()),
                     "time_s_median": part["solve_time_s"].median(),
                     "largest_m_median": part["max_distance_m"].median(),
                     "largest_m_min": part["max_distance_m"].min(), "largest_m_max": part["max_distance_m"].max(),
                     "lb_m": part["lower_bound_m"].iloc[0], "gap_pct_median": part["gap_pct"].median(),
                     "gap_pct_min": part["gap_pct"].min(), "gap_pct_max": part["gap_pct"].max()})
    return pd.DataFrame(rows, columns=ANYTIME_COLUMNS)


def anytime_markdown(table: pd.DataFrame) -> str:
    """The table as markdown: budget ``-`` for the solvers run beside the anytime ones."""
    lines = ["| Instance | Solver | Budget [s] | Runs | Time [s] (median) | Largest route [m]: median (min - max) "
             "| Gap to LB [%] (median) | Not ok |", "|---|---|---|---|---|---|---|---|"]
    for row in table.itertuples():
        budget = "-" if pd.isna(row.budget_s) else f"{row.budget_s:g}"
        lines.append(f"| {row.instance} | `{row.solver}` | {budget} | {row.runs} | {row.time_s_median:.3g} | "
                     f"{row.largest_m_median:.1f} ({row.largest_m_min:.1f} - {row.largest_m_max:.1f}) | "
                     f"{row.gap_pct_median:.2f} | {row.not_ok} |")
    return "\n".join(lines) + "\n"


def anytime_figure(table: pd.DataFrame) -> Figure:
    """Gap to the lower bound against solve time, one panel per instance (see the module docstring)."""
    instances = sorted(table["instance"].unique())
    colours = solver_colours(sorted(table["solver"].unique()))
    fig, axes = plt.subplots(1, max(len(instances), 1), figsize=(5 * max(len(instances), 1), 4), squeeze=False)
    for ax, instance in zip(axes[0], instances):
        part = table[table["instance"] == instance]
        for solver, rows in part.groupby("solver", sort=True):
            colour = colours[solver]
            if rows["budget_s"].isna().all():
                row = rows.iloc[0]
                ax.plot([row.time_s_median], [row.gap_pct_median], "o", color=colour, label=solver)
                ax.axhline(row.gap_pct_median, color=colour, linestyle="--", linewidth=0.8)
                continue
            rows = rows.sort_values("time_s_median")
            ax.plot(rows["time_s_median"], rows["gap_pct_median"], "-o", color=colour, label=solver)
            ax.fill_between(rows["time_s_median"], rows["gap_pct_min"], rows["gap_pct_max"], color=colour, alpha=0.2)
        ax.set_xscale("log")
        ax.set_xlabel("solve time [s] (log)")
        ax.set_ylabel("largest route over the lower bound [%]")
        ax.set_title(f"{instance} (lower bound {part['lb_m'].iloc[0] / 1000:.2f} km)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_anytime(results_dir: str | Path, solves: list[dict], provenance: dict, command: str) -> list[Path]:
    """Write ``anytime.csv``, ``anytime.md`` and ``anytime.png`` under ``results_dir``; their paths."""
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    table = anytime_table(solves)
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
            "Every distance is recomputed from the routes by `mrtpp.problem.evaluate`; the gap is the largest "
            "route over the lower bound of `mrtpp.bounds` (valid on non-metric matrices).\n",
            anytime_markdown(table), f"![quality against time]({png.name})\n"]
    md.write_text("\n".join(text))
    fig = anytime_figure(table)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return [csv, md, png]
