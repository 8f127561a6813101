"""Plots of stored results, drawn from summary tables (:func:`mrtpp.report.tables.summarise`) only.

- :func:`plot_groups`: Table I (Section V-B) as a picture. Per group, the mean solve time (log scale)
  and the mean gap of the largest route to the best-known solution (to the lower bound when a
  best-known is missing) per instance, the solvers side by side at each instance so that none hides
  another. A solver with a timed-out, crashed or infeasible run is drawn on a strip of its own above
  the gap panel: its penalty distance (30 km, the paper's rule) would otherwise stretch the axis until
  the solvers that answered differ by a flat line.
- :func:`plot_tradeoff`: the trade-off picture of ann-benchmarks for one or a few instances: mean solve
  time (log) against mean largest route, one labelled point per solver with its std both ways, the
  lower bound and the best-known as horizontal lines; failed and infeasible solvers on a strip above.
- :func:`plot_routes`: a Fig. 4-style picture of one instance's routes along their collision-free paths.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import Bbox

from mrtpp.report.figures import new_figure, save_png
from mrtpp.sources.scenario import is_spec, spec_size

OK, FAILED, INFEASIBLE = "ok", "failed", "infeasible"
"""States of a summary row: every run answered feasibly; a run timed out or crashed; a run infeasible."""

MARKERS = {OK: "o", FAILED: "X", INFEASIBLE: "v"}
STATE_LABELS = {OK: "every run feasible", FAILED: "a run timed out or crashed (penalty)",
                INFEASIBLE: "a run infeasible"}

DODGE_WIDTH = 0.8
"""Share of the space between two instances over which the solvers of one instance spread."""

MARGIN = 0.08
"""Empty margin above and below the plotted values, as a share of their span."""


def solver_colours(solvers: list[str]) -> dict[str, tuple]:
    """One colour per solver, in order, the same in every plot of a table (distinct up to 20 solvers)."""
    palette = colormaps["tab10" if len(solvers) <= 10 else "tab20"].colors
    return {name: palette[k % len(palette)] for k, name in enumerate(solvers)}


def run_state(table: pd.DataFrame) -> pd.Series:
    """:data:`FAILED`, :data:`INFEASIBLE` or :data:`OK` per summary row (failures win over infeasibility)."""
    failed = (table["timeouts"] + table["crashes"]) > 0
    return pd.Series(np.where(failed, FAILED, np.where(table["infeasible"] > 0, INFEASIBLE, OK)),
                     index=table.index)


def dodge(count: int) -> np.ndarray:
    """Offsets from an instance's x position for ``count`` solvers, centred, within :data:`DODGE_WIDTH`."""
    if count <= 1:
        return np.zeros(max(count, 0))
    step = DODGE_WIDTH / count
    return (np.arange(count) - (count - 1) / 2) * step


def gap_panel_data(part: pd.DataFrame) -> pd.DataFrame:
    """What the gap panel of one group draws, one row per summary row of ``part``.

    Columns: ``instance``, ``solver``, ``x`` (the instance's index plus the solver's dodge offset),
    ``gap_pct`` (mean gap of the largest route to the reference, percent), ``err_pct`` (the largest
    route's std in percent of the reference), ``state`` (:func:`run_state`) and ``reference``
    (``best-known`` when every row has one, else ``lower bound``).
    """
    instances = list(dict.fromkeys(part["instance"]))
    solvers = list(dict.fromkeys(part["solver"]))
    offsets = dict(zip(solvers, dodge(len(solvers))))
    known = part["best_known_km"].notna().all() and (part["best_known_km"] > 0).all()
    reference_km = part["best_known_km"] if known else part["lb_km_mean"]
    gap = part["gap_best_known_pct_mean"] if known else part["gap_pct_mean"]
    return pd.DataFrame({
        "instance": part["instance"], "solver": part["solver"],
        "x": [instances.index(i) + offsets[s] for i, s in zip(part["instance"], part["solver"])],
        "gap_pct": gap, "err_pct": 100.0 * part["dist_km_std"] / reference_km,
        "state": run_state(part), "reference": "best-known" if known else "lower bound",
    }, index=part.index)


def gap_limits(data: pd.DataFrame) -> tuple[float, float]:
    """Gap axis limits (percent) that hold every :data:`OK` row with its error bar, and zero.

    Rows with a failed or infeasible run are left out: they go on the strip above the panel.
    """
    ok = data[(data["state"] == OK) & data["gap_pct"].notna()]
    if ok.empty:
        return 0.0, 10.0
    err = ok["err_pct"].fillna(0.0)
    low = min(0.0, float((ok["gap_pct"] - err).min()))
    high = max(float((ok["gap_pct"] + err).max()), low + 1.0)
    pad = MARGIN * (high - low)
    return low - pad, high + pad


def _strip(ax: Axes, x, solvers, states, colours, notes) -> list[tuple]:
    """Markers of failed and infeasible rows on a thin axis of their own, one row per solver (so a note
    always sits beside its own marker); returns the notes as labels for :func:`_place_labels` (empty
    notes are left out)."""
    present = set(solvers)
    rows = [solver for solver in colours if solver in present]
    ax.set_ylim(0, max(len(rows), 1))
    ax.set_yticks([])
    ax.set_facecolor("#f4f4f4")
    labels = []
    for xk, solver, state, note in zip(x, solvers, states, notes):
        y = len(rows) - 0.5 - rows.index(solver)
        face = "none" if state == INFEASIBLE else colours[solver]
        ax.scatter([xk], [y], marker=MARKERS[state], s=45, facecolors=face, edgecolors=colours[solver],
                   linewidths=1.4, zorder=3)
        if note:
            labels.append((ax, xk, y, note, colours[solver], 6.5, STRIP_OFFSETS))
    return labels


LABEL_OFFSETS = ((5, 4), (5, -12), (-5, 4), (-5, -12), (5, 14), (5, -22), (-5, 14), (-5, -22))
"""Where a label may go, in points from its point, tried in order until it overlaps no earlier label."""

STRIP_OFFSETS = ((7, -2.5), (-7, -2.5))
"""Where a strip note may go: level with its marker, right of it or else left (its row is its own)."""

STRIP_ROW_HEIGHT = 0.3
"""Height of one solver's row on a group figure's failure strip, in the height ratios of its panels (5 each)."""


def _annotate(ax: Axes, x: float, y: float, text: str, colour, size: float, dx: float, dy: float):
    """``text`` at ``(dx, dy)`` points from ``(x, y)``, on a pale backing so that grid and reference
    lines under it do not cross the letters."""
    return ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=size, color=colour,
                       ha="left" if dx > 0 else "right",
                       bbox={"boxstyle": "square,pad=0.1", "facecolor": "white", "alpha": 0.9, "linewidth": 0})


POINT_HALF_PT = 3.5
"""Half the side of the square a labelled point keeps free of labels, in points (a default marker's radius is 3)."""


def _point_box(ax: Axes, x: float, y: float) -> Bbox:
    """The display-space square around data point ``(x, y)`` that no label may cover."""
    cx, cy = ax.transData.transform((x, y))
    half = POINT_HALF_PT * ax.figure.dpi / 72.0
    return Bbox.from_extents(cx - half, cy - half, cx + half, cy + half)


def _place_labels(fig: Figure, labels: list[tuple]) -> None:
    """Write each ``(ax, x, y, text, colour, fontsize[, offsets])`` label beside its point, at the first of
    its offsets (default :data:`LABEL_OFFSETS`) where it stays inside its axes and overlaps no labelled
    point and no label placed before (the first one when none is free).

    The figure's layout is computed first (without rendering), so that every label's extent is final.
    """
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    placed = [_point_box(ax, x, y) for ax, x, y, *_ in labels]
    for ax, x, y, text, colour, size, *rest in labels:
        offsets = rest[0] if rest else LABEL_OFFSETS
        free = None
        for dx, dy in offsets:
            label = _annotate(ax, x, y, text, colour, size, dx, dy)
            box = label.get_window_extent(renderer)
            label.remove()
            frame = ax.get_window_extent(renderer)
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            if inside and not any(box.overlaps(other) for other in placed):
                free = (dx, dy)
                break
        dx, dy = free or offsets[0]
        label = _annotate(ax, x, y, text, colour, size, dx, dy)
        placed.append(label.get_window_extent(renderer))


def _legend(fig: Figure, colours: dict[str, tuple], states: set[str], references: list[Line2D]) -> None:
    """Solvers by colour, run states by marker, the reference lines; right of the panels."""
    handles = [Line2D([], [], color=c, marker="o", linestyle="", label=s) for s, c in colours.items()]
    handles += [Line2D([], [], color="0.3", marker=MARKERS[state], linestyle="",
                       markerfacecolor="none" if state == INFEASIBLE else "0.3", label=STATE_LABELS[state])
                for state in (OK, FAILED, INFEASIBLE) if state in states]
    fig.legend(handles=handles + references, loc="outside right center", fontsize=8, frameon=False)


def _runs_note(row) -> str:
    """``2/3 fail`` or ``1/3 inf.``: how many of a row's runs failed (timed out or crashed), else were infeasible."""
    failed = int(row.timeouts + row.crashes)
    if failed:
        return f"{failed}/{int(row.trials)} fail"
    return f"{int(row.infeasible)}/{int(row.trials)} inf."


GROUPS_WIDTH_IN = 18.0
"""Widest the panels of :func:`groups_figure` may be side by side (inches); narrow groups share a row."""


def groups_figure(table: pd.DataFrame, title: str = "") -> Figure:
    """The figure of :func:`plot_groups`: per group a time panel, a failure strip and a gap panel, one
    above the other; the groups in as many columns as fit :data:`GROUPS_WIDTH_IN` (one for Table I's
    wide groups, three for the families' one-instance groups)."""
    groups = list(dict.fromkeys(table["group"]))
    colours = solver_colours(list(dict.fromkeys(table["solver"])))
    widest = max(table.groupby("group", sort=False)["instance"].nunique())
    panel_in = min(4.0 + 0.9 * widest, 14.0)
    columns = max(1, min(len(groups), int(GROUPS_WIDTH_IN // panel_in)))
    failing = table[run_state(table) != OK]
    strip_rows = [max(failing.loc[failing["group"] == group, "solver"].nunique(), 1) for group in groups]
    band_rows = [max(strip_rows[start:start + columns]) for start in range(0, len(groups), columns)]
    fig = new_figure(figsize=(columns * panel_in + 2.5, sum(7.0 + 0.45 * n for n in band_rows)),
                     layout="constrained")
    grid = fig.add_gridspec(3 * len(band_rows), columns,
                            height_ratios=[r for n in band_rows for r in (5, STRIP_ROW_HEIGHT * n, 5)])
    states, labels = set(), []
    for index, group in enumerate(groups):
        part = table[table["group"] == group]
        data = gap_panel_data(part)
        states |= set(data["state"])
        band, column = divmod(index, columns)
        time_ax = fig.add_subplot(grid[3 * band, column])
        strip_ax = fig.add_subplot(grid[3 * band + 1, column], sharex=time_ax)
        gap_ax = fig.add_subplot(grid[3 * band + 2, column], sharex=time_ax)
        instances = list(dict.fromkeys(part["instance"]))
        for solver, rows in data.groupby("solver", sort=False):
            lines = part.loc[rows.index]
            if len(instances) > 1:
                time_ax.plot(rows["x"], lines["time_s_mean"], color=colours[solver], alpha=0.35, linewidth=1)
            for state, chosen in rows.groupby("state"):
                face = "none" if state == INFEASIBLE else colours[solver]
                time_ax.errorbar(chosen["x"], part.loc[chosen.index, "time_s_mean"],
                                 yerr=_log_error(part.loc[chosen.index, "time_s_mean"],
                                                 part.loc[chosen.index, "time_s_std"]),
                                 color=colours[solver], marker=MARKERS[state], markerfacecolor=face,
                                 linestyle="", capsize=2)
                if state == OK:
                    gap_ax.errorbar(chosen["x"], chosen["gap_pct"], yerr=chosen["err_pct"], color=colours[solver],
                                    marker="o", linestyle="", capsize=2)
        bad = data[data["state"] != OK]
        labels += _strip(strip_ax, bad["x"], bad["solver"], bad["state"], colours,
                         [_runs_note(r) if r.trials > 1 else "" for r in part.loc[bad.index].itertuples()])
        gap_ax.axhline(0.0, color="k", linestyle="--", linewidth=1)
        gap_ax.set_ylim(*gap_limits(data))
        time_ax.set_yscale("log")
        time_ax.set_ylabel("mean solve time [s]")
        strip_ax.set_ylabel("failed /\ninfeasible", fontsize=8, rotation=0, ha="right", va="center")
        gap_ax.set_ylabel(f"largest route: gap to {data['reference'].iloc[0]} [%]")
        if len(instances) == 1:
            ticks, names = data["x"], data["solver"]
            time_ax.set_title(f"{group}: {instances[0]}" if group else instances[0])
        else:
            ticks, names = np.arange(len(instances)), instances
            time_ax.set_title(group)
        gap_ax.set_xticks(ticks, names, rotation=35, ha="right", rotation_mode="anchor")
        for ax in (time_ax, strip_ax):
            ax.tick_params(labelbottom=False)
        for ax in (time_ax, gap_ax):
            ax.grid(alpha=0.3)
    trials = ", ".join(str(n) for n in sorted(set(table["trials"].astype(int))))
    fig.suptitle(f"{title}: mean ± std over {trials} trial(s) per solver" if title else
                 f"mean ± std over {trials} trial(s) per solver")
    reference = Line2D([], [], color="k", linestyle="--", label=f"{data['reference'].iloc[0]} (gap 0)")
    _legend(fig, colours, states, [reference])
    _place_labels(fig, labels)
    return fig


def _log_error(mean: pd.Series, std: pd.Series) -> np.ndarray:
    """Error bars (lower, upper) for a log axis: the lower one stops short of zero."""
    mean, std = np.asarray(mean, dtype=np.float64), np.asarray(std, dtype=np.float64)
    std = np.nan_to_num(std)
    return np.vstack([np.minimum(std, 0.9 * mean), std])


def plot_groups(table: pd.DataFrame, out_png: str | Path, title: str = "") -> Path:
    """Write :func:`groups_figure` of ``table`` (titled with the grid name ``title``) to ``out_png``."""
    return save_png(groups_figure(table, title), out_png, dpi=120)


def tradeoff_instances(table: pd.DataFrame) -> list[tuple[str, str]]:
    """(group, instance) pairs the trade-off figure shows: the smallest and the largest instance of each
    group by (tasks, robots), so that a Table I grid gives four panels and a one-instance grid one."""
    picks = []
    for group, part in table.groupby("group", sort=False):
        instances = sorted(dict.fromkeys(part["instance"]),  # problem files stay in the grid's order
                           key=lambda name: spec_size(name) if is_spec(name) else (0, 0))
        for instance in dict.fromkeys((instances[0], instances[-1])):
            picks.append((group, instance))
    return picks


def _tradeoff_panel(main: Axes, strip: Axes | None, part: pd.DataFrame, colours: dict[str, tuple]) -> list[tuple]:
    """One instance: solvers that answered on ``main``, the others on ``strip`` above it (``None`` when no
    solver of the figure failed); returns the labels naming them (for :func:`_place_labels`)."""
    states = run_state(part)
    ok = part[states == OK].sort_values("time_s_mean")
    for r in ok.itertuples():
        main.errorbar([r.time_s_mean], [r.dist_km_mean], xerr=_log_error([r.time_s_mean], [r.time_s_std]),
                      yerr=[[r.dist_km_std], [r.dist_km_std]], color=colours[r.solver], marker="o", capsize=2)
    bound_km = float(part["lb_km_mean"].iloc[0])
    best_km = float(part["best_known_km"].iloc[0])
    main.axhline(bound_km, color="k", linestyle="--", linewidth=1)
    values = [bound_km] + list(ok["dist_km_mean"] + ok["dist_km_std"]) + list(ok["dist_km_mean"] - ok["dist_km_std"])
    if math.isfinite(best_km):
        main.axhline(best_km, color="tab:green", linestyle=":", linewidth=1.5)
        values.append(best_km)
    low, high = min(values), max(values)
    pad = MARGIN * max(high - low, 0.05)
    main.set_ylim(low - pad, high + pad)
    main.set_xscale("log")
    bad = part[states != OK].sort_values("time_s_mean")
    labels = [] if strip is None else _strip(strip, bad["time_s_mean"], bad["solver"], states[bad.index], colours,
                                             [f"{r.solver} {r.dist_km_mean:.1f} km, {_runs_note(r)}"
                                              for r in bad.itertuples()])
    times = part["time_s_mean"]
    main.set_xlim(times.min() / 2.5, times.max() * (6.0 if len(bad) else 2.5))
    main.grid(alpha=0.3)
    return [(main, r.time_s_mean, r.dist_km_mean, r.solver, colours[r.solver], 8) for r in ok.itertuples()] + labels


def tradeoff_figure(table: pd.DataFrame, title: str = "", picks: list[tuple[str, str]] | None = None) -> Figure:
    """The figure of :func:`plot_tradeoff`: one panel per (group, instance) of ``picks``
    (default :func:`tradeoff_instances`), two panels a row."""
    picks = picks or tradeoff_instances(table)
    colours = solver_colours(list(dict.fromkeys(table["solver"])))
    columns = min(len(picks), 2)
    rows = math.ceil(len(picks) / columns)
    parts = [table[(table["group"] == group) & (table["instance"] == instance)] for group, instance in picks]
    states = set().union(*(set(run_state(part)) for part in parts))
    strips = bool(states - {OK})  # a strip above each panel only when some solver failed or was infeasible
    fig = new_figure(figsize=(6.0 * columns + 2.5, 5.0 * rows), layout="constrained")
    grid = fig.add_gridspec((2 if strips else 1) * rows, columns, height_ratios=([1.4, 5] if strips else [1]) * rows)
    labels = []
    for k, ((group, instance), part) in enumerate(zip(picks, parts)):
        name = f"{instance} ({group})" if group else instance
        if strips:
            strip = fig.add_subplot(grid[2 * (k // columns), k % columns])
            main = fig.add_subplot(grid[2 * (k // columns) + 1, k % columns], sharex=strip)
            strip.tick_params(labelbottom=False)
            strip.set_title(name)
            strip.set_ylabel("failed /\ninfeasible", fontsize=8, rotation=0, ha="right", va="center")
        else:
            strip, main = None, fig.add_subplot(grid[k // columns, k % columns])
            main.set_title(name)
        labels += _tradeoff_panel(main, strip, part, colours)
        main.set_xlabel("mean solve time [s]")
        main.set_ylabel("mean largest route [km]")
    trials = ", ".join(str(n) for n in sorted(set(table["trials"].astype(int))))
    fig.suptitle((f"{title}: " if title else "") + f"solve time against largest route, mean ± std over {trials} "
                 "trial(s)")
    references = [Line2D([], [], color="k", linestyle="--", label="lower bound")]
    if table["best_known_km"].notna().any():
        references.append(Line2D([], [], color="tab:green", linestyle=":", label="best-known"))
    _legend(fig, colours, states, references)
    _place_labels(fig, labels)
    return fig


def plot_tradeoff(table: pd.DataFrame, out_png: str | Path, title: str = "",
                  picks: list[tuple[str, str]] | None = None) -> Path:
    """Write :func:`tradeoff_figure` of ``table`` (titled with the grid name ``title``) to ``out_png``."""
    return save_png(tradeoff_figure(table, title, picks), out_png, dpi=120)


def plot_routes(pmap, robots: np.ndarray, tasks: np.ndarray, routes: list[list[int]], legs, out_png: str | Path,
                title: str = "") -> Path:
    """Fig. 4 style: obstacles, depots as triangles, tasks coloured by robot, each route along its paths.

    ``robots`` (R, 2) and ``tasks`` (T, 2) are the depots and the tasks in metres; ``legs[r]`` holds route
    ``r``'s legs, depot to depot, each a (k, 2) array of waypoints in metres, as they were planned
    (:class:`mrtpp.harness.routes.RoutePicture`).
    """
    from mrtpp.report.mapplot import plot_map

    fig = new_figure(figsize=(11, 7))
    ax = fig.subplots()
    plot_map(pmap, ax)
    colours = colormaps["tab20"](np.linspace(0, 1, max(len(routes), 1)))
    for robot, route in enumerate(routes):
        colour = colours[robot % len(colours)]
        for points in legs[robot]:
            ax.plot(points[:, 0], points[:, 1], color=colour, linewidth=0.9)
        if route:
            ax.scatter(tasks[route, 0], tasks[route, 1], color=colour, s=14, zorder=3)
        ax.scatter(*robots[robot], marker="^", color=colour, edgecolor="k", s=40, zorder=4)
    ax.set_title(title)
    fig.tight_layout()
    return save_png(fig, out_png, dpi=130)
