"""Plots of stored results: solve time and largest route per instance (Table I as lines), and a
Fig. 4-style picture of one instance's routes drawn along their real collision-free paths."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def plot_groups(table: pd.DataFrame, out_png: str | Path) -> Path:
    """Per group: mean solve time (log scale) and mean largest route per instance, a line per solver."""
    groups = list(dict.fromkeys(table["group"]))
    fig, axes = plt.subplots(2, len(groups), figsize=(6.5 * len(groups), 8), squeeze=False)
    for column, group in enumerate(groups):
        part = table[table["group"] == group]
        instances = list(dict.fromkeys(part["instance"]))
        x = np.arange(len(instances))
        for solver, lines in part.groupby("solver", sort=False):
            lines = lines.set_index("instance").reindex(instances)
            axes[0, column].errorbar(x, lines["time_s_mean"], yerr=lines["time_s_std"], marker="o", capsize=3,
                                     label=solver)
            axes[1, column].errorbar(x, lines["dist_km_mean"], yerr=lines["dist_km_std"], marker="o", capsize=3,
                                     label=solver)
        bound = part.drop_duplicates("instance").set_index("instance").reindex(instances)["lb_km_mean"]
        axes[1, column].plot(x, bound, "k--", marker="_", markersize=18, label="lower bound")
        axes[0, column].set_yscale("log")
        axes[0, column].set_ylabel("solve time [s]")
        axes[1, column].set_ylabel("largest route [km]")
        axes[0, column].set_title(group or "instances")
        for row in (0, 1):
            axes[row, column].set_xticks(x, instances, rotation=45)
            axes[row, column].grid(alpha=0.3)
        axes[1, column].legend(fontsize=8)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png


def plot_routes(pmap, robots: np.ndarray, tasks: np.ndarray, routes: list[list[int]], planner,
                out_png: str | Path, title: str = "") -> Path:
    """Fig. 4 style: obstacles, depots as triangles, tasks coloured by robot, each route along its paths.

    ``planner`` is a :class:`mrtpp.planning.base.PathPlanner`; every leg is replanned with it.
    """
    from mrtpp.report.mapplot import plot_map

    fig, ax = plt.subplots(figsize=(11, 7))
    plot_map(pmap, ax)
    colours = plt.get_cmap("tab20")(np.linspace(0, 1, max(len(routes), 1)))
    for robot, route in enumerate(routes):
        colour = colours[robot % len(colours)]
        stops = [robots[robot]] + [tasks[j] for j in route] + [robots[robot]]
        for a, b in zip(stops[:-1], stops[1:]):
            path = planner.plan(a, b)
            points = path.points if path is not None else np.array([a, b])
            ax.plot(points[:, 0], points[:, 1], color=colour, linewidth=0.9)
        if route:
            ax.scatter(tasks[route, 0], tasks[route, 1], color=colour, s=14, zorder=3)
        ax.scatter(*robots[robot], marker="^", color=colour, edgecolor="k", s=40, zorder=4)
    ax.set_title(title)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=130)
    plt.close(fig)
    return out_png
