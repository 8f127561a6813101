"""Table-I-style summaries built from stored runs only (nothing is rerun).

Rules of the paper (Section V-B): a run past its limit, or one that crashed, counts as the limit and the
penalty distance (stored that way by the runner). Infeasible runs keep their real distances when they
visit every task once (else the penalty), are counted in their own column and flagged in the markdown
next to the distance they contribute to; bold marks the best among solvers with no such run.
The lower bound is :func:`mrtpp.core.bounds.lower_bound_m` per instance (valid on non-metric matrices); the
gap is the largest route over that bound, in percent, averaged over the trials. The best-known is the
least feasible largest route ever stored for the same instance (:mod:`mrtpp.store.best_known`);
``best_known_km`` is its mean over the trials and ``gap_best_known_pct_mean`` the mean gap to it over the
runs that are not infeasible (an infeasible run may undercut every feasible one, so it has no such gap).
Both gaps are of feasible answers against valid references, so neither is ever negative.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mrtpp.core.files import output_path
from mrtpp.sources.scenario import spec_size

COLUMNS = ["group", "instance", "solver", "trials", "time_s_mean", "time_s_std", "dist_km_mean",
           "dist_km_std", "lb_km_mean", "gap_pct_mean", "best_known_km", "gap_best_known_pct_mean", "timeouts",
           "crashes", "infeasible"]


def summarise(rows: list[dict], solver_order: list[str] | None = None,
              group_instances: dict[str, list[str]] | None = None,
              best_known_m: dict[str, float] | None = None) -> pd.DataFrame:
    """One line per (group, instance, solver): means and standard deviations over the trials.

    Rows come group by group, in each group instance by instance, in the order of ``group_instances``
    (group name to its instances, as the grid lists them; an instance may sit in several groups, as
    Table I's T200R50 does), else groups as first stored and instances by tasks, then robots.
    ``best_known_m`` maps a problem hash to its best-known largest route in metres.
    """
    if not rows:
        return pd.DataFrame(columns=COLUMNS)
    frame = pd.DataFrame(rows)
    frame["gap_pct"] = 100.0 * (frame["max_distance_m"] / frame["lower_bound_m"] - 1.0)
    known = best_known_m or {}
    hashes = frame["problem_hash"] if "problem_hash" in frame else pd.Series([None] * len(frame))
    frame["best_m"] = [known.get(key, np.nan) for key in hashes]
    answered = frame["status"] != "infeasible"
    frame["gap_best_pct"] = np.where(answered, 100.0 * (frame["max_distance_m"] / frame["best_m"] - 1.0), np.nan)
    grouped = frame.groupby(["grp", "instance", "solver"], sort=False)
    table = pd.DataFrame({
        "trials": grouped.size(),
        "time_s_mean": grouped["solve_time_s"].mean(),
        "time_s_std": grouped["solve_time_s"].std(ddof=0),
        "dist_km_mean": grouped["max_distance_m"].mean() / 1000.0,
        "dist_km_std": grouped["max_distance_m"].std(ddof=0) / 1000.0,
        "lb_km_mean": grouped["lower_bound_m"].mean() / 1000.0,
        "gap_pct_mean": grouped["gap_pct"].mean(),
        "best_known_km": grouped["best_m"].mean() / 1000.0,
        "gap_best_known_pct_mean": grouped["gap_best_pct"].mean(),
        "timeouts": grouped["status"].apply(lambda s: int((s == "timeout").sum())),
        "crashes": grouped["status"].apply(lambda s: int((s == "crashed").sum())),
        "infeasible": grouped["status"].apply(lambda s: int((s == "infeasible").sum())),
    }).reset_index().rename(columns={"grp": "group"})
    solvers = solver_order or list(dict.fromkeys(frame["solver"]))
    order = group_instances or {group: sorted(set(part), key=spec_size)
                                for group, part in frame.groupby("grp", sort=False)["instance"]}
    table["_s"] = table["solver"].map({name: k for k, name in enumerate(solvers)})
    table["_i"] = [order[g].index(i) for g, i in zip(table["group"], table["instance"])]
    table["_g"] = table["group"].map({name: k for k, name in enumerate(order)})
    table = table.sort_values(["_g", "_i", "_s"]).drop(columns=["_s", "_i", "_g"])
    return table[COLUMNS].reset_index(drop=True)


def _number(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, or an en dash when unknown (NaN)."""
    return "–" if pd.isna(value) else f"{value:.{digits}f}"


def _cell(mean: float, std: float, bold: bool, digits: int | None) -> str:
    """``mean ± std`` with fixed decimals, or three significant digits when ``digits`` is None."""
    text = f"{mean:.3g} ± {std:.2g}" if digits is None else f"{mean:.{digits}f} ± {std:.{digits}f}"
    return f"**{text}**" if bold else text


def to_markdown(table: pd.DataFrame) -> str:
    """The paper's layout: one row per instance, time [s] and largest route [km] per solver.

    The best mean of each instance among the solvers whose every run was feasible is bold; ``†n`` marks
    n infeasible runs, ``⏱n`` n timeouts or crashes.
    Lower bound and each solver's mean gap follow in a second table.
    """
    if table.empty:
        return "_no runs stored_\n"
    solvers = list(dict.fromkeys(table["solver"]))
    head = ["Group", "Instance"] + [f"{s} time [s]" for s in solvers] + [f"{s} dist [km]" for s in solvers]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    gaps_head = ["Instance", "LB [km]", "Best known [km]"] + [f"{s} gap LB / BK [%]" for s in solvers]
    gaps = ["| " + " | ".join(gaps_head) + " |", "|" + "---|" * len(gaps_head)]
    for (group, instance), part in table.groupby(["group", "instance"], sort=False):
        part = part.set_index("solver")
        clean = part[(part["timeouts"] + part["crashes"] + part["infeasible"]) == 0]
        ranked = clean if not clean.empty else part
        best_time = ranked["time_s_mean"].min()
        best_dist = ranked["dist_km_mean"].min()
        times, dists, gap_cells = [], [], []
        for solver in solvers:
            if solver not in part.index:
                times.append("")
                dists.append("")
                gap_cells.append("")
                continue
            r = part.loc[solver]
            eligible = solver in ranked.index
            times.append(_cell(r.time_s_mean, r.time_s_std, eligible and np.isclose(r.time_s_mean, best_time), None))
            marks = ""
            if r.infeasible:
                marks += f" †{int(r.infeasible)}"
            if r.timeouts + r.crashes:
                marks += f" ⏱{int(r.timeouts + r.crashes)}"
            dists.append(_cell(r.dist_km_mean, r.dist_km_std, eligible and np.isclose(r.dist_km_mean, best_dist), 2)
                         + marks)
            gap_cells.append(f"{r.gap_pct_mean:.2f} / {_number(r.gap_best_known_pct_mean, 2)}")
        lines.append("| " + " | ".join([group, instance] + times + dists) + " |")
        gaps.append("| " + " | ".join([instance, f"{part['lb_km_mean'].iloc[0]:.2f}",
                                       _number(part["best_known_km"].iloc[0], 2)] + gap_cells) + " |")
    long = ["| Instance | Solver | Time [s] | Largest route [km] | Gap to LB [%] | Gap to best-known [%] | Infeasible "
            "| Timeouts + crashes |", "|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        long.append(f"| {r.instance} | {r.solver} | {r.time_s_mean:.3g} ± {r.time_s_std:.2g} | "
                    f"{r.dist_km_mean:.2f} ± {r.dist_km_std:.2f} | {r.gap_pct_mean:.2f} | "
                    f"{_number(r.gap_best_known_pct_mean, 2)} | {r.infeasible} | {r.timeouts + r.crashes} |")
    legend = ("\nBold: best mean per instance among solvers with every run feasible. †n: n runs infeasible "
              "(kept with their real distance when every task is visited once, else scored as the penalty "
              "distance). ⏱n: n runs timed out or crashed (scored as the time limit and the penalty distance).\n")
    gaps_legend = ("\nLB: the lower bound (valid on non-metric matrices); BK: the best-known solution, the least "
                   "feasible largest route stored for the same draws. Gaps are means over the trials; the gap to BK "
                   "leaves out infeasible runs.\n")
    return ("\n".join(lines) + "\n" + legend + "\n" + "\n".join(gaps) + "\n" + gaps_legend + "\nEvery "
            "solver over all instances:\n\n" + overall_markdown(overall(table)) + "\nOne line per "
            "solver and instance:\n\n" + "\n".join(long) + "\n")


def overall(table: pd.DataFrame) -> pd.DataFrame:
    """One line per solver over every instance of ``table`` (an instance in two groups counts once).

    The time is the median of the per-instance mean times with their least and greatest; the largest
    route and both gaps are means over the instances (the gap to BK over the instances where it is
    known, i.e. that have a run that is not infeasible); infeasible runs, timeouts and crashes are summed.
    Lines come by mean largest route, least first.
    """
    once = table.drop_duplicates(["instance", "solver"])
    grouped = once.groupby("solver", sort=False)
    lines = pd.DataFrame({
        "instances": grouped.size(),
        "time_s_median": grouped["time_s_mean"].median(),
        "time_s_min": grouped["time_s_mean"].min(),
        "time_s_max": grouped["time_s_mean"].max(),
        "dist_km_mean": grouped["dist_km_mean"].mean(),
        "gap_best_known_pct_mean": grouped["gap_best_known_pct_mean"].mean(),
        "gap_best_known_instances": grouped["gap_best_known_pct_mean"].count(),
        "gap_pct_mean": grouped["gap_pct_mean"].mean(),
        "infeasible": grouped["infeasible"].sum(),
        "timeouts_crashes": grouped["timeouts"].sum() + grouped["crashes"].sum(),
    }).reset_index()
    return lines.sort_values("dist_km_mean", kind="stable").reset_index(drop=True)


def overall_markdown(lines: pd.DataFrame) -> str:
    """:func:`overall` as markdown; bold marks the least time, route and gaps."""
    if lines.empty:
        return ""
    best = {column: lines[column].min() for column in
            ("time_s_median", "dist_km_mean", "gap_best_known_pct_mean", "gap_pct_mean")}

    def bold(text: str, column: str, value: float) -> str:
        return f"**{text}**" if np.isclose(value, best[column]) else text

    out = ["| Solver | Median time [s] (range) | Largest route [km] | Gap to BK [%] | Gap to LB [%] "
           "| Infeasible / timeouts + crashes |", "|---|---|---|---|---|---|"]
    for r in lines.itertuples():
        time = bold(f"{r.time_s_median:.3g}", "time_s_median", r.time_s_median)
        if not np.isclose(r.time_s_min, r.time_s_max):
            time += f" ({r.time_s_min:.3g} to {r.time_s_max:.3g})"
        gap_bk = bold(_number(r.gap_best_known_pct_mean, 2), "gap_best_known_pct_mean", r.gap_best_known_pct_mean)
        if 0 < r.gap_best_known_instances < r.instances:
            gap_bk += f" ({r.gap_best_known_instances} of {r.instances} instances)"
        out.append(f"| {r.solver} | {time} | {bold(f'{r.dist_km_mean:.2f}', 'dist_km_mean', r.dist_km_mean)} | "
                   f"{gap_bk} | {bold(f'{r.gap_pct_mean:.2f}', 'gap_pct_mean', r.gap_pct_mean)} | "
                   f"{r.infeasible} / {r.timeouts_crashes} |")
    return ("\n".join(out) + f"\n\nOver the {lines['instances'].max()} instances: median (least to greatest) of the "
            "per-instance mean solve times; largest route and gaps are means over the instances (a gap to BK "
            "only where some run is not infeasible); run counts are summed. Lines by largest route.\n")


def write_tables(table: pd.DataFrame, out_dir: str | Path, name: str, footer: str = "") -> tuple[Path, Path]:
    """Write ``<name>.csv`` and ``<name>.md`` under ``out_dir`` (with ``footer`` markdown after the tables).

    File names come from :func:`mrtpp.core.files.output_path` (the whole grid name, made safe).
    """
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    csv_path, md_path = output_path(out_dir, name, ".csv"), output_path(out_dir, name, ".md")
    table.to_csv(csv_path, index=False, float_format="%.6g")
    md_path.write_text(to_markdown(table) + ("\n" + footer if footer else ""))
    return csv_path, md_path
