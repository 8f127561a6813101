"""Plots of summary tables (mrtpp/report/plots.py): penalties off the gap axis, solvers side by side."""

import numpy as np
import pandas as pd
import pytest

from mrtpp.report.plots import (
    DODGE_WIDTH,
    FAILED,
    INFEASIBLE,
    OK,
    dodge,
    gap_limits,
    gap_panel_data,
    groups_figure,
    plot_groups,
    plot_tradeoff,
    tradeoff_figure,
    tradeoff_instances,
)
from mrtpp.report.tables import COLUMNS

SOLVERS = ("auction", "lrca", "cbba", "lkh3", "ortools", "milp-lkh3")


def line(group, instance, solver, time_s, dist_km, dist_std=0.05, trials=3, timeouts=0, infeasible=0,
         lb_km=12.0, best_km=12.2):
    """A summary row; a gap to the best-known only when no run is infeasible (as in summarise)."""
    return {"group": group, "instance": instance, "solver": solver, "trials": trials, "time_s_mean": time_s,
            "time_s_std": 0.1 * time_s, "dist_km_mean": dist_km, "dist_km_std": dist_std, "lb_km_mean": lb_km,
            "gap_pct_mean": 100 * (dist_km / lb_km - 1), "best_known_km": best_km,
            "gap_best_known_pct_mean": np.nan if infeasible == trials else 100 * (dist_km / best_km - 1),
            "timeouts": timeouts, "crashes": 0, "infeasible": infeasible}


def table1_like(best_km=12.2) -> pd.DataFrame:
    """Two groups; lkh3 times out on one instance (30 km penalty), ortools infeasible at 17 km."""
    rows = []
    for group, instances in (("Fixed Number of Tasks", ("T200R20", "T200R60", "T100R50")),
                             ("Fixed Number of Robots", ("T150R50", "T500R50"))):
        for k, instance in enumerate(instances):
            rows += [line(group, instance, "auction", 0.002, 12.3 + 0.01 * k, best_km=best_km),
                     line(group, instance, "lrca", 0.003, 12.3 + 0.01 * k, best_km=best_km),
                     line(group, instance, "cbba", 0.4, 12.35, best_km=best_km),
                     line(group, instance, "milp-lkh3", 0.4, 12.9, best_km=best_km)]
            timeout = instance == "T200R60"
            rows.append(line(group, instance, "lkh3", 600.0 if timeout else 40.0, 30.0 if timeout else 13.1,
                             dist_std=0.0, trials=1 if timeout else 3, timeouts=1 if timeout else 0,
                             best_km=best_km))
            rows.append(line(group, instance, "ortools", 0.2, 17.0, infeasible=3, best_km=best_km))
    return pd.DataFrame(rows, columns=COLUMNS)


def axes_by_label(fig, text):
    return [ax for ax in fig.axes if text in ax.get_ylabel()]


def test_dodge_spreads_solvers_apart_within_the_instance_slot():
    for count in (1, 2, 6, 8):
        offsets = dodge(count)
        assert len(set(np.round(offsets, 9))) == count
        assert np.allclose(offsets, -offsets[::-1])
        assert np.all(np.abs(offsets) < DODGE_WIDTH / 2)


def test_gap_data_sets_failed_and_infeasible_runs_apart():
    table = table1_like()
    part = table[table["group"] == "Fixed Number of Tasks"]
    data = gap_panel_data(part)
    state = dict(zip(zip(data["instance"], data["solver"]), data["state"]))
    assert state[("T200R60", "lkh3")] == FAILED and state[("T200R20", "lkh3")] == OK
    assert state[("T200R20", "ortools")] == INFEASIBLE and state[("T200R20", "auction")] == OK
    assert set(data["reference"]) == {"best-known"}
    auction = data[(data["instance"] == "T200R20") & (data["solver"] == "auction")].iloc[0]
    assert auction.gap_pct == pytest.approx(100 * (12.3 / 12.2 - 1))
    assert auction.err_pct == pytest.approx(100 * 0.05 / 12.2)
    for _, positions in data.groupby("instance")["x"]:
        assert positions.nunique() == len(positions)
    no_best = gap_panel_data(table1_like(best_km=np.nan).query("group == 'Fixed Number of Tasks'"))
    assert set(no_best["reference"]) == {"lower bound"}
    assert no_best["gap_pct"].iloc[0] == pytest.approx(100 * (12.3 / 12.0 - 1))


def test_penalties_do_not_stretch_the_gap_axis():
    data = gap_panel_data(table1_like())
    penalty_gap = float(data.loc[data["state"] == FAILED, "gap_pct"].max())
    assert penalty_gap > 100
    low, high = gap_limits(data)
    ok = data[data["state"] == OK]
    assert low <= min(0.0, float((ok["gap_pct"] - ok["err_pct"]).min()))
    assert high >= float((ok["gap_pct"] + ok["err_pct"]).max())
    assert high < 10 and high < penalty_gap / 10
    assert gap_limits(data[data["state"] != OK]) == (0.0, 10.0)


def test_groups_figure_has_a_titled_row_per_group_and_no_hidden_solvers():
    table = table1_like()
    fig = groups_figure(table, "table1")
    gap_axes = axes_by_label(fig, "gap to best-known")
    assert len(gap_axes) == 2
    for ax, group in zip(gap_axes, ("Fixed Number of Tasks", "Fixed Number of Robots")):
        assert ax.get_ylim() == pytest.approx(gap_limits(gap_panel_data(table[table["group"] == group])))
        assert ax.get_ylim()[1] < 10
    titles = [ax.get_title() for ax in axes_by_label(fig, "solve time")]
    assert titles == ["Fixed Number of Tasks", "Fixed Number of Robots"]
    assert "table1" in fig.get_suptitle() and "instances" not in " ".join(titles)
    assert axes_by_label(fig, "solve time")[0].get_yscale() == "log"
    time_ax = axes_by_label(fig, "solve time")[0]
    xs = np.concatenate([np.asarray(line.get_xdata(), dtype=float) for line in time_ax.get_lines()
                         if line.get_marker() in ("o", "X", "v")])
    assert len(np.unique(np.round(xs, 9))) == len(xs) == 3 * len(SOLVERS)


def test_one_instance_grid_names_solvers_on_the_axis():
    table = table1_like().query("instance == 'T500R50'").assign(group="")
    fig = groups_figure(table, "bench-T500R50")
    gap_ax = axes_by_label(fig, "gap to")[0]
    assert [t.get_text() for t in gap_ax.get_xticklabels()] == list(SOLVERS[:2]) + ["cbba", "milp-lkh3",
                                                                                   "lkh3", "ortools"]
    assert axes_by_label(fig, "solve time")[0].get_title() == "T500R50"


def test_one_instance_groups_share_rows_and_wide_groups_stay_one_above_the_other():
    one = table1_like()
    families = pd.concat([one[one["instance"] == name].assign(group=name) for name in
                          ("T200R20", "T200R60", "T100R50", "T150R50")])
    wide = pd.DataFrame([line(group, f"T{100 + 10 * k}R10", solver, 0.002, 12.3) for group in ("A", "B")
                         for k in range(10) for solver in ("auction", "lrca")], columns=COLUMNS)
    for table, columns in ((families, 3), (table1_like(), 2), (wide, 1)):
        fig = groups_figure(table, "grid")
        lefts = {round(ax.get_position().x0, 3) for ax in axes_by_label(fig, "solve time")}
        assert len(lefts) == columns
        assert len(axes_by_label(fig, "gap to")) == table["group"].nunique()


def test_tradeoff_shows_the_smallest_and_largest_instance_of_each_group():
    table = table1_like()
    assert tradeoff_instances(table) == [("Fixed Number of Tasks", "T100R50"), ("Fixed Number of Tasks", "T200R60"),
                                         ("Fixed Number of Robots", "T150R50"), ("Fixed Number of Robots", "T500R50")]
    fig = tradeoff_figure(table, "table1")
    mains = axes_by_label(fig, "largest route [km]")
    assert len(mains) == 4
    for ax in mains:
        low, high = ax.get_ylim()
        assert ax.get_xscale() == "log"
        assert low < 12.0 and 12.9 < high < 14.0
        assert {h.get_ydata()[0] for h in ax.get_lines() if len(h.get_xdata()) == 2} >= {12.0, 12.2}
    names = {t.get_text() for ax in mains for t in ax.texts}
    assert {"auction", "lrca", "cbba", "milp-lkh3"} <= names
    strip_notes = " ".join(t.get_text() for ax in axes_by_label(fig, "failed") for t in ax.texts)
    assert "lkh3 30.0 km, 1/1 fail" in strip_notes and "ortools 17.0 km, 3/3 inf." in strip_notes


def test_plots_are_written_and_not_empty(tmp_path):
    table = table1_like()
    for path in (plot_groups(table, tmp_path / "g.png", "grid"),
                 plot_tradeoff(table.query("instance == 'T150R50'"), tmp_path / "one.png")):
        assert path.exists() and path.stat().st_size > 10_000
