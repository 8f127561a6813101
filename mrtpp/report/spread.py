"""How far apart the solvers are, instance by instance: ``<grid>-spread.csv`` and ``.md``.

For a grid over instance families (:mod:`mrtpp.sources.families`) the question is whether an instance set can
tell solvers apart. Per instance (one line per group and instance of the summary of
:func:`mrtpp.report.tables.summarise`): the lower bound, the best-known, how far the best-known is
above the bound (what the bound leaves open), each solver's mean gap to the best-known, and the
spread, the largest mean route over the smallest among the solvers with every run feasible.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mrtpp.core.files import output_path


def spread_table(table: pd.DataFrame) -> pd.DataFrame:
    """One line per (group, instance) of a :func:`~mrtpp.report.tables.summarise` table."""
    lines = []
    for (group, instance), part in table.groupby(["group", "instance"], sort=False):
        clean = part[(part["infeasible"] == 0) & (part["timeouts"] + part["crashes"] == 0)]
        best_km, lb_km = part["best_known_km"].iloc[0], part["lb_km_mean"].iloc[0]
        line = {"group": group, "instance": instance, "trials": int(part["trials"].max()), "lb_km": lb_km,
                "best_known_km": best_km, "best_known_over_lb_pct": 100.0 * (best_km / lb_km - 1.0),
                "spread_pct": (100.0 * (clean["dist_km_mean"].max() / clean["dist_km_mean"].min() - 1.0)
                               if len(clean) > 1 else np.nan),
                "best_solver": clean.loc[clean["dist_km_mean"].idxmin(), "solver"] if len(clean) else ""}
        for row in part.itertuples():
            line[f"gap_bk_pct {row.solver}"] = row.gap_best_known_pct_mean
        lines.append(line)
    return pd.DataFrame(lines)


def _pct(value: float) -> str:
    return "–" if pd.isna(value) else f"{value:.2f}"


def spread_markdown(spread: pd.DataFrame, name: str) -> str:
    """The markdown of :func:`spread_table`."""
    solvers = [column.split(" ", 1)[1] for column in spread.columns if column.startswith("gap_bk_pct ")]
    lines = [f"# {name}: how far apart the solvers are\n",
             "Per instance (mean over the trials): the lower bound, the best-known and how far it is above "
             "the bound, each solver's gap to the best-known [%], and the spread: the largest mean route "
             "over the smallest, among the solvers with every run feasible.\n",
             "| group | instance | LB [km] | BK [km] | BK over LB [%] | " + " | ".join(f"`{s}`" for s in solvers)
             + " | spread [%] | best |",
             "|---|---|---|---|---|" + "---|" * len(solvers) + "---|---|"]
    for row in spread.to_dict("records"):
        cells = [_pct(row[f"gap_bk_pct {s}"]) for s in solvers]
        lines.append(f"| {row['group']} | {row['instance']} | {row['lb_km']:.2f} | {row['best_known_km']:.2f} | "
                     f"{_pct(row['best_known_over_lb_pct'])} | " + " | ".join(cells)
                     + f" | {_pct(row['spread_pct'])} | `{row['best_solver']}` |")
    return "\n".join(lines) + "\n"


def write_spread(table: pd.DataFrame, results_dir: str | Path, name: str) -> list[Path]:
    """``<name>-spread.csv`` and ``.md``; the files written."""
    spread = spread_table(table)
    csv_path, md_path = output_path(results_dir, name, "-spread.csv"), output_path(results_dir, name, "-spread.md")
    spread.to_csv(csv_path, index=False, float_format="%.6g")
    md_path.write_text(spread_markdown(spread, name))
    return [csv_path, md_path]
