"""Runs against published values: ``<grid>-vs-published.csv`` and ``.md`` (the literature's best results).

For every stored run of an instance with a published value (:class:`mrtpp.store.best_known.Published`, in the
instance's own length unit, not km): the largest route, its gap to the published value and to the
lower bound, in percent. The markdown has one line per instance and one column per solver (mean over the
trials), the lower bound and the gap of the published value over it, and names every run that is
ahead of the published value by more than its rounding (its routes are kept as the best-known solution).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mrtpp.store.best_known import Published
from mrtpp.core.files import output_path

COLUMNS = ["instance", "solver", "trials", "published", "largest_mean", "gap_published_pct_mean",
           "gap_lb_pct_mean", "lower_bound", "ahead_of_published", "infeasible", "failed"]


def published_table(rows: list[dict], published: dict[str, Published], solver_order: list[str],
                    instance_order: list[str]) -> pd.DataFrame:
    """One line per (instance, solver) of the ``rows`` whose problem has a published value."""
    mine = [row for row in rows if row.get("problem_hash") in published]
    if not mine:
        return pd.DataFrame(columns=COLUMNS)
    frame = pd.DataFrame(mine)
    frame["published"] = [published[key].max_distance_m for key in frame["problem_hash"]]
    frame["rounding"] = [published[key].rounding for key in frame["problem_hash"]]
    ok = frame["status"] == "ok"
    frame["largest"] = np.where(ok, frame["max_distance_m"], np.nan)
    frame["gap_published"] = 100.0 * (frame["largest"] / frame["published"] - 1.0)
    frame["gap_lb"] = 100.0 * (frame["largest"] / frame["lower_bound_m"] - 1.0)
    grouped = frame.groupby(["instance", "solver"], sort=False)
    table = pd.DataFrame({
        "trials": grouped.size(),
        "published": grouped["published"].first(),
        "largest_mean": grouped["largest"].mean(),
        "gap_published_pct_mean": grouped["gap_published"].mean(),
        "gap_lb_pct_mean": grouped["gap_lb"].mean(),
        "lower_bound": grouped["lower_bound_m"].first(),
        "ahead_of_published": grouped.apply(
            lambda part: int((part["largest"] < part["published"] - part["rounding"]).sum()), include_groups=False),
        "infeasible": grouped["status"].apply(lambda s: int((s == "infeasible").sum())),
        "failed": grouped["status"].apply(lambda s: int(s.isin(["timeout", "crashed"]).sum())),
    }).reset_index()
    table["_i"] = table["instance"].map({name: k for k, name in enumerate(instance_order)})
    table["_s"] = table["solver"].map({name: k for k, name in enumerate(solver_order)})
    return table.sort_values(["_i", "_s"]).drop(columns=["_i", "_s"])[COLUMNS].reset_index(drop=True)


def _gap(value: float) -> str:
    return "–" if pd.isna(value) else f"{value:+.2f}%"


def published_markdown(table: pd.DataFrame, name: str, sources: list[str]) -> str:
    """The instance-by-solver markdown of :func:`published_table`."""
    solvers = list(dict.fromkeys(table["solver"]))
    lines = [f"# {name}: against the best published results\n",
             "Largest route (the instance's length unit) and its gap to the best published value; "
             "the lower bound is `mrtpp.core.bounds.lower_bound_m`, and its column gives the gap of the "
             "published value over it. Bold: ahead of the published value.\n",
             "| instance | best published | lower bound (gap) | " + " | ".join(f"`{s}`" for s in solvers) + " |",
             "|---|---|---|" + "---|" * len(solvers)]
    for instance, part in table.groupby("instance", sort=False):
        by_solver = part.set_index("solver")
        value, bound = part["published"].iloc[0], part["lower_bound"].iloc[0]
        cells = []
        for solver in solvers:
            if solver not in by_solver.index or pd.isna(by_solver.loc[solver, "largest_mean"]):
                cells.append("–")
                continue
            r = by_solver.loc[solver]
            text = f"{r.largest_mean:.2f} ({_gap(r.gap_published_pct_mean)})"
            cells.append(f"**{text}**" if r.ahead_of_published else text)
        lines.append(f"| {instance} | {value:.2f} | {bound:.2f} ({_gap(100 * (value / bound - 1))}) | "
                     + " | ".join(cells) + " |")
    means = table.groupby("solver", sort=False)["gap_published_pct_mean"].mean()
    lines.append("| mean gap | | | " + " | ".join(_gap(means.get(s, np.nan)) for s in solvers) + " |")
    ahead = table[table["ahead_of_published"] > 0]
    lines.append("")
    lines.append("Ahead of the published value: " + (", ".join(f"`{r.solver}` on {r.instance}" for r in
                                                            ahead.itertuples()) if len(ahead) else "no run") + ".")
    lines.append("")
    lines.append("Published values: " + "; ".join(sorted(set(sources))) + ".")
    return "\n".join(lines) + "\n"


def write_vs_published(rows: list[dict], published: dict[str, Published], results_dir: str | Path, name: str,
                       solver_order: list[str], instance_order: list[str]) -> list[Path]:
    """``<name>-vs-published.csv`` and ``.md`` when any run has a published value; the files written."""
    table = published_table(rows, published, solver_order, instance_order)
    if table.empty:
        return []
    csv_path = output_path(results_dir, name, "-vs-published.csv")
    md_path = output_path(results_dir, name, "-vs-published.md")
    table.to_csv(csv_path, index=False, float_format="%.6g")
    sources = [published[key].source for key in {row.get("problem_hash") for row in rows} if key in published]
    md_path.write_text(published_markdown(table, name, sources))
    return [csv_path, md_path]
