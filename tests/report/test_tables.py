"""Summary tables: row order follows the grid's groups, an instance in two groups sits in its place in each."""

from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.store.best_known import BestKnown, Published, reference_lengths
from mrtpp.report.build import grid_rows
from mrtpp.report.summary import COLUMNS, grid_summary
from mrtpp.report.tables import overall, overall_markdown, summarise

FIXED_TASKS = ("T200R40", "T200R50", "T200R60", "T100R50")
FIXED_ROBOTS = ("T150R50", "T200R50", "T250R50")


def stored_row(instance: str, solver: str, config: BenchConfig) -> dict:
    """A stored run as the store hands it back, with only what the summary reads."""
    entry = next(e for e in config.solvers if e.label == solver)
    return {"instance": instance, "trial": 0, "solver": solver, "config_hash": config.config_hash(entry),
            "status": "ok", "solve_time_s": 1.0, "max_distance_m": 2000.0, "lower_bound_m": 1000.0,
            "problem_hash": instance}


def test_an_instance_in_two_groups_keeps_its_place_in_each():
    config = BenchConfig(name="order", groups=(Group.of("tasks", instances=list(FIXED_TASKS)),
                                               Group.of("robots", instances=list(FIXED_ROBOTS))),
                         solvers=(SolverEntry("auction", "auction"), SolverEntry("lkh3", "lkh3")), trials=1)
    stored = [stored_row(i, s, config) for i in reversed(FIXED_TASKS + FIXED_ROBOTS[::2]) for s in ("lkh3", "auction")]
    table = summarise(grid_rows(config, stored), ["auction", "lkh3"], config.group_instances())
    for group, instances in (("tasks", FIXED_TASKS), ("robots", FIXED_ROBOTS)):
        part = table[table["group"] == group]
        assert list(dict.fromkeys(part["instance"])) == list(instances)
        assert list(part["solver"]) == ["auction", "lkh3"] * len(instances)
    assert list(dict.fromkeys(table["group"])) == ["tasks", "robots"]


def test_without_the_grid_instances_go_by_tasks_then_robots():
    config = BenchConfig(name="order", groups=(Group.of("tasks", instances=list(FIXED_TASKS)),),
                         solvers=(SolverEntry("auction", "auction"),), trials=1)
    table = summarise(grid_rows(config, [stored_row(i, "auction", config) for i in FIXED_TASKS]))
    assert list(table["instance"]) == ["T100R50", "T200R40", "T200R50", "T200R60"]


def test_the_overall_line_counts_an_instance_in_two_groups_once():
    config = BenchConfig(name="overall", groups=(Group.of("tasks", instances=["T200R40", "T200R50"]),
                                                 Group.of("robots", instances=["T200R50"])),
                         solvers=(SolverEntry("auction", "auction"), SolverEntry("lkh3", "lkh3")), trials=1)
    stored = []
    for instance, auction_s, lkh3_m in (("T200R40", 1.0, 3000.0), ("T200R50", 3.0, 5000.0)):
        stored.append({**stored_row(instance, "auction", config), "solve_time_s": auction_s})
        stored.append({**stored_row(instance, "lkh3", config), "max_distance_m": lkh3_m, "status": "infeasible"})
    table = summarise(grid_rows(config, stored), ["auction", "lkh3"], config.group_instances(),
                      {"T200R40": 2000.0, "T200R50": 2000.0})
    lines = overall(table).set_index("solver")
    assert list(lines.index) == ["auction", "lkh3"]
    assert lines.loc["auction", "instances"] == 2
    assert lines.loc["auction", "time_s_median"] == 2.0
    assert (lines.loc["auction", "time_s_min"], lines.loc["auction", "time_s_max"]) == (1.0, 3.0)
    assert lines.loc["lkh3", "dist_km_mean"] == 4.0
    assert lines.loc["lkh3", "infeasible"] == 2
    assert lines.loc["lkh3", "gap_best_known_instances"] == 0
    assert lines.loc["auction", "gap_best_known_pct_mean"] == 0.0
    markdown = overall_markdown(overall(table))
    assert "| auction | 2 (1 to 3) | **2.00** | **0.00** | **100.00** | 0 / 0 |" in markdown
    assert "| lkh3 | **1** | 4.00 | – | 300.00 | 2 / 0 |" in markdown


def test_the_end_of_run_summary_has_a_row_per_instance_and_solver_and_the_grid_totals():
    config = BenchConfig(name="end", groups=(Group.of("g", instances=["T200R50", "T200R40"]),),
                         solvers=(SolverEntry("auction", "auction"), SolverEntry("lkh3", "lkh3")), trials=1)
    stored = [{**stored_row("T200R40", "lkh3", config), "status": "timeout"},
              stored_row("T200R40", "auction", config),
              {**stored_row("T200R50", "auction", config), "status": "infeasible", "max_distance_m": 1200.0},
              {**stored_row("T200R50", "lkh3", config), "status": "crashed"}]
    known = reference_lengths({"T200R40": BestKnown("T200R40", "T200R40-t0", 1600.0, [], "auction", "2026-01-01")},
                              {"T200R50": Published("T200R50", "T200R50", 1000.0, "a paper")})
    summary = grid_summary("end", config, stored, known)
    assert summary.title == "end: largest route and solve time (mean ± std over trials)" and summary.columns == COLUMNS
    assert [row[:2] for row in summary.rows] == [["T200R50", "auction"], ["T200R50", "lkh3"], ["T200R40", "auction"],
                                                 ["T200R40", "lkh3"]]  # the grid's order, not the store's
    assert summary.rows[2] == ["T200R40", "auction", "1", "1 ± 0", "2.00 ± 0.00", "1.00", "100.00", "1.60", "25.00",
                               "0", "0"]
    assert summary.rows[0][-2:] == ["0", "1"] and summary.rows[1][-2:] == ["1", "0"]
    assert summary.rows[0][7] == "1.00"  # the published value is the reference where nothing of ours is
    assert (summary.timeouts, summary.crashes, summary.infeasible) == (1, 1, 1)
    assert summary.totals_line() == ("in the grid: 1 timeouts (scored as the paper scores them), 1 crashes, "
                                     "1 infeasible solutions")
    empty = grid_summary("end", config, [], known)
    assert empty.rows == [] and (empty.timeouts, empty.crashes, empty.infeasible) == (0, 0, 0)
