"""The report of the Fig. 3 path experiment: ``paths.csv``, ``paths.md``, ``paths.png`` and the paper comparison.

The experiment (:func:`mrtpp.experiments.paths.run_paths_experiment`) runs the queries and returns their
summary table; this module writes it out, as :mod:`mrtpp.report.build` does for a benchmark grid.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from mrtpp.experiments.paths import PathsConfig
from mrtpp.sources import paper_figures
from mrtpp.core.provenance import machine, versions
from mrtpp.report.vs_paper import write_paths_vs_paper


def report_footer(config: PathsConfig, tests: int, results_dir: str | os.PathLike) -> list[str]:
    """Markdown lines: the command that reproduces the run, the machine (with its load) and the versions."""
    maps = " ".join(f"--map {entry.env}={entry.map}" for entry in config.maps)
    host = machine()
    load = os.getloadavg()
    found = versions()
    for name in ("torch", "threadpoolctl"):
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return ["", f"Command: `mrtpp reproduce paths --queries {tests} {maps} --results {results_dir}`.", "",
            f"Machine: {host['processor']}, {host['cpus']} cores ({host['system']} {host['machine']}); load "
            f"average when this report was written (1, 5, 15 min): {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} "
            "(a load above the core count means the timed queries shared the cores with other work).", "",
            "Versions: " + ", ".join(f"{k} {v}" for k, v in sorted(found.items())) + ".", ""]


def write_paths_report(table: pd.DataFrame, results_dir: str | os.PathLike,
                       config: PathsConfig | None = None) -> list[Path]:
    """Write ``paths.csv``, ``paths.md`` and ``paths.png`` into ``results_dir``; return their paths.

    With ``config``, ``paths.md`` ends with the reproducing command, the machine and the versions.
    ``paths-vs-paper.csv`` and ``.md`` set the table beside the paper's Fig. 3 and check its claims
    (:mod:`mrtpp.report.vs_paper`).
    """
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    csv_path = results_dir / "paths.csv"
    md_path = results_dir / "paths.md"
    table.to_csv(csv_path, index=False, float_format="%.4f")
    footer = None
    if config is not None:
        footer = report_footer(config, int(table["tests"].max()), results_dir)
    md_path.write_text(paths_markdown(table, footer))
    maps = {entry.env: entry.map for entry in config.maps} if config is not None else None
    return [csv_path, md_path, plot_paths(table, results_dir / "paths.png"),
            *write_paths_vs_paper(table, results_dir, maps)]


def paths_markdown(table: pd.DataFrame, footer: list[str] | None = None) -> str:
    """Markdown: per map, every planner's figures next to the paper's Fig. 3 values; ``footer`` lines last."""
    lines = ["# Path planners (Fig. 3, Section V-A)", "",
             "Failures (no path or slower than the limit) count as the penalty length. "
             "Over-optimum is relative to `exact` (the visibility-graph optimum), over successful "
             "queries. Expansions: nodes a node search expanded (cells; jump points for `jps`); "
             "against A*, over the queries both solved: the mean reduction of expansions, max(0, 1 - "
             "expansions / A*'s), and the share of paths no longer than A*'s (the Neural A* paper's Exp "
             "and Opt), for planners that expand cells. Paper values: Fig. 3 of the paper (its own maps and machine).", ""]
    head = ["planner", "time ms mean", "time ms median", "length m mean", "failures",
            "over opt % mean", "over opt % max", "collisions", "expansions mean", "exp. reduction vs A* %",
            "no longer than A* %", "paper time ms", "paper length m"]
    paper_fig3 = paper_figures.fig3_means()
    for env, part in table.groupby("env", sort=False):
        lines += [f"## {env} ({int(part['tests'].iloc[0])} tests)", "",
                  "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        best_time = part["time_ms_mean"].min()
        best_length = part["length_m_mean"].min()
        for row in part.itertuples():
            paper = paper_fig3.get((env, row.planner))
            time_text = f"{row.time_ms_mean:.3f}"
            length_text = f"{row.length_m_mean:.2f}"
            cells = [
                row.planner,
                f"**{time_text}**" if row.time_ms_mean == best_time else time_text,
                f"{row.time_ms_median:.3f}",
                f"**{length_text}**" if row.length_m_mean == best_length else length_text,
                str(row.failures), f"{row.over_optimum_pct_mean:.2f}", f"{row.over_optimum_pct_max:.2f}",
                str(row.collisions), _number(row.expansions_mean, "{:.0f}"),
                _number(row.exp_reduction_pct, "{:.1f}"), _number(row.no_longer_pct, "{:.1f}"),
                f"{paper[0]:.2f}" if paper else "", f"{paper[1]:.2f}" if paper else "",
            ]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        for row in part.itertuples():
            if np.isfinite(row.encoder_ms_mean):
                lines += [f"`{row.planner}`: {row.encoder_ms_mean:.3f} ms of its {row.time_ms_mean:.3f} ms per "
                          f"query in the encoder, the rest in search and smoothing.", ""]
    return "\n".join(lines + (footer or []))


def _number(value: float, fmt: str) -> str:
    return fmt.format(value) if np.isfinite(value) else ""


def plot_paths(table: pd.DataFrame, out_png: str | os.PathLike) -> Path:
    """Fig. 3 style: per map, mean time (log scale) and mean length per planner, paper values hatched;
    a third row with the mean expansions of the node searches (log scale), when any planner has them."""
    envs = list(dict.fromkeys(table["env"]))
    planners = list(dict.fromkeys(table["planner"]))
    colours = dict(zip(planners, matplotlib.colormaps["tab10"](np.arange(len(planners)))))
    searches = [p for p in planners if np.isfinite(table.loc[table["planner"] == p, "expansions_mean"]).any()]
    n_rows = 3 if searches else 2
    fig = Figure(figsize=(4.6 * len(envs), 3.5 * n_rows))
    axes = fig.subplots(n_rows, len(envs), squeeze=False)
    width = 0.4
    paper_fig3, paper_timeout_ms = paper_figures.fig3_means(), paper_figures.fig3_time_limit_ms()
    for column, env in enumerate(envs):
        part = table[table["env"] == env].set_index("planner")
        x = np.arange(len(planners))
        for row, (metric, label, index) in enumerate(
            (("time_ms_mean", "mean time [ms]", 0), ("length_m_mean", "mean length [m]", 1))
        ):
            ax = axes[row, column]
            ours = [part[metric].get(p, np.nan) for p in planners]
            paper = [paper_fig3.get((env, p), (np.nan, np.nan))[index] for p in planners]
            ax.bar(x - width / 2, ours, width, color=[colours[p] for p in planners], label="ours")
            ax.bar(x + width / 2, paper, width, color=[colours[p] for p in planners], alpha=0.35,
                   hatch="//", label="paper")
            ax.set_xticks(x, planners, rotation=30)
            ax.set_ylabel(label)
            ax.grid(axis="y", alpha=0.3)
            if row == 0:
                ax.set_yscale("log")
                ax.set_title(f"{env} ({int(part['tests'].iloc[0])} tests)")
                for xi, value in zip(x, paper):
                    if value >= paper_timeout_ms:
                        ax.annotate("paper:\ntimeout", (xi + width / 2, value), ha="center", va="bottom", fontsize=7)
                        ax.set_ylim(top=6.0 * value)
        if searches:
            ax = axes[2, column]
            values = [part["expansions_mean"].get(p, np.nan) for p in searches]
            bars = ax.bar(np.arange(len(searches)), values, 0.6, color=[colours[p] for p in searches])
            for bar, p in zip(bars, searches):
                reduction = part["exp_reduction_pct"].get(p, np.nan)
                if np.isfinite(reduction):
                    ax.annotate(f"-{reduction:.0f}% vs A*", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                                ha="center", va="bottom", fontsize=8)
            ax.set_xticks(np.arange(len(searches)),
                          [f"{p}\n(jump points)" if p == "jps" else p for p in searches], rotation=30)
            if np.isfinite(values).any():  # every search of this map may have failed: nothing to scale
                ax.set_yscale("log")
            ax.set_ylabel("mean expansions (ours)")
            ax.grid(axis="y", alpha=0.3)
        if column == 0:
            axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=120)
    return out_png
