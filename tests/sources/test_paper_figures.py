"""The one reader of the paper's figures (mrtpp/sources/paper_figures.py) and the modules that ask it."""

import csv
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pandas as pd

from mrtpp.sources import paper_figures
from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.harness.estimate import estimate_seconds
from mrtpp.experiments.paths import SUMMARY_COLUMNS
from mrtpp.report.paths import paths_markdown
from mrtpp.report.vs_paper import PAPER_PLANNERS, PAPER_SOLVERS, PROPOSED, load_paper_fig3, load_paper_table1
from repo_paths import REPO

PAPER = REPO / "mrtpp" / "scenarios" / "paper"


def csv_rows(name: str) -> list[dict]:
    """The packaged file read with the csv module, independently of the reader."""
    with (PAPER / name).open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_table1_holds_what_the_csv_holds():
    rows = csv_rows("table1.csv")
    table = paper_figures.table1()
    assert len(table) == len(rows) == 108
    assert list(table.columns) == list(rows[0])
    for row, got in zip(rows, table.itertuples(index=False)):
        assert (got.group, got.instance, got.solver) == (row["group"], row["instance"], row["solver"])
        for column in ("time_s_mean", "time_s_std", "dist_km_mean", "dist_km_std"):
            assert getattr(got, column) == float(row[column]), (row, column)
    # a few known cells of Table I
    cell = table.set_index(["group", "instance", "solver"])
    assert tuple(cell.loc[("Fixed Number of Robots", "T500R50", "auction")]) == (1.18, 0.11, 14.52, 1.34)
    assert cell.loc[("Fixed Number of Tasks", "T200R20", "cbba"), "time_s_mean"] == 601.7
    assert cell.loc[("Fixed Number of Tasks", "T200R50", "ortools"), "time_s_mean"] == 60.77
    assert cell.loc[("Fixed Number of Robots", "T200R50", "ortools"), "time_s_mean"] == 70.35


def test_fig3_holds_what_the_csv_holds():
    rows = csv_rows("fig3.csv")
    means = paper_figures.fig3_means()
    assert list(means) == [(row["env"], row["planner"]) for row in rows]
    for row in rows:
        assert means[(row["env"], row["planner"])] == (float(row["time_ms_mean"]), float(row["length_m_mean"]))
    assert means[("small", "ovs")] == (3.04, 34.36) and means[("large", "neural-astar")] == (1499.99, 3499.99)
    frame = paper_figures.fig3()
    assert list(frame.columns) == ["env", "planner", "time_ms_mean", "length_m_mean"] and len(frame) == 15


def test_names_and_facts_follow_the_data():
    table1, fig3 = csv_rows("table1.csv"), csv_rows("fig3.csv")
    assert paper_figures.table1_solvers() == tuple(dict.fromkeys(r["solver"] for r in table1)) == PAPER_SOLVERS
    assert PAPER_SOLVERS == ("ortools", "lkh3", "milp-lkh3", "cbba", "lrca", "auction")
    assert paper_figures.fig3_planners() == tuple(dict.fromkeys(r["planner"] for r in fig3)) == PAPER_PLANNERS
    assert PAPER_PLANNERS == ("ovs", "jps", "rrtstar", "neural-astar", "astar")
    assert paper_figures.proposed_solver() == PROPOSED == "auction"
    # the limit is the time Fig. 3 prints for the planner that failed every query
    assert paper_figures.fig3_time_limit_ms() == 1499.99 == paper_figures.fig3_means()[("large", "neural-astar")][0]


def test_mean_time_per_instance_and_solver_takes_the_first_row():
    first = {}
    for row in csv_rows("table1.csv"):
        first.setdefault((row["instance"], row["solver"]), float(row["time_s_mean"]))
    assert len(first) == 17 * 6
    for (instance, solver), value in first.items():
        assert paper_figures.table1_mean_time_s(instance, solver) == value
    assert paper_figures.table1_mean_time_s("T200R50", "ortools") == 60.77  # Fixed Number of Tasks, not 70.35
    assert paper_figures.table1_mean_time_s("T8R2", "auction") is None
    assert paper_figures.table1_mean_time_s("T200R50", "auction-ls") is None


def test_the_report_loaders_are_the_reader_and_copies_are_handed_out():
    pd.testing.assert_frame_equal(load_paper_table1(), paper_figures.table1())
    pd.testing.assert_frame_equal(load_paper_fig3(), paper_figures.fig3())
    spoiled = paper_figures.table1()
    spoiled["time_s_mean"] = -1.0
    assert (paper_figures.table1()["time_s_mean"] > 0).all()
    assert paper_figures.table1_mean_time_s("T200R20", "ortools") == 51.83


def test_the_reader_is_core():
    """It imports neither the experiments (mrtpp.harness, mrtpp.experiments) nor the report."""
    code = ("import sys, mrtpp.sources.paper_figures as p; p.table1(); p.fig3_means(); p.fig3_time_limit_ms(); "
            "print(sorted(m for m in sys.modules if m.startswith(('mrtpp.harness', 'mrtpp.experiments', 'mrtpp.report'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"


# Pinned with the estimate as it was before the paper's times moved from code to the reader.
ESTIMATE_PER_SOLVER = {"ortools": 966.43, "lkh3": 1172.75, "milp-lkh3": 611.6999999999999, "cbba": 2428.7,
                       "lrca": 612.6999999999999, "auction": 611.63, "ortools-minmax": 4.0}


def estimate_config() -> BenchConfig:
    """T200R50 in Table I's second group (its first group's times answer), T500R50, and one instance the paper lacks."""
    return BenchConfig(name="est", groups=(Group.of("Fixed Number of Robots", instances=["T200R50", "T500R50"]),
                                           Group.of("g", instances=["T8R2", "T100R50"])),
                       solvers=tuple(SolverEntry(n, n) for n in ESTIMATE_PER_SOLVER), trials=2,
                       time_limit_s=610.0, grace_s=1.0, budget_s=1.0)


def test_estimate_gives_the_same_numbers_as_before():
    config = estimate_config()
    for entry in config.solvers:
        assert estimate_seconds(replace(config, solvers=(entry,), trials=1), []) == (
            ESTIMATE_PER_SOLVER[entry.name], 2440.0, 4), entry.name
    assert estimate_seconds(config, []) == (12815.819999999996, 34160.0, 56)
    stored = [{"instance": "T8R2", "trial": 0, "solver": "lrca", "config_hash": "old", "solve_time_s": 0.5}]
    assert estimate_seconds(config, stored) == (11691.419999999998, 34160.0, 56)


def test_paths_markdown_shows_the_papers_fig3_values():
    rows = [{"env": env, "planner": planner, "tests": 10, "time_ms_mean": 1.0, "time_ms_median": 1.0,
             "length_m_mean": 40.0, "failures": 0, "over_optimum_pct_mean": 0.0, "over_optimum_pct_max": 0.0,
             "collisions": 0, "expansions_mean": np.nan, "exp_reduction_pct": np.nan, "no_longer_pct": np.nan,
             "encoder_ms_mean": np.nan}
            for env, planner in (("small", "ovs"), ("large", "neural-astar"), ("large", "exact"))]
    text = paths_markdown(pd.DataFrame(rows, columns=SUMMARY_COLUMNS))
    assert "| 3.04 | 34.36 |" in text and "| 1499.99 | 3499.99 |" in text
    assert [line for line in text.splitlines() if line.startswith("| exact ")][0].endswith("|  |  |")
