"""The scaling study on two tiny sizes: records, skip rule, resume, OVS-vs-exact evaluation, outputs."""

import csv
from dataclasses import replace

import numpy as np
import pytest

from mrtpp.core import registry
from mrtpp.harness.config import Group, SolverEntry, load_config
from mrtpp.experiments.scaling import (RECORD_KEYS, exact_problem, growth_exponent, run_scaling, scaling_config,
                                      solve_records)
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.core.problem import Solution, evaluate
from mrtpp.store.results import ResultsStore
from mrtpp.report.scaling import comparison_table, scaling_table, write_scaling
from mrtpp.sources.scenario import derive_seed, draw_instance


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scaling")
    patch = pytest.MonkeyPatch()
    patch.setitem(registry.TASK_SOLVERS, "raising", "tests.solvers_for_tests:RaisingSolver")
    config = replace(load_config("scaling"), groups=(Group.of("", instances=["T10R2", "T16R3"]),), time_limit_s=60.0,
                     solvers=(SolverEntry("auction", "auction"), SolverEntry("cbba-warped", "cbba-warped"),
                              SolverEntry("raising", "raising")))
    store = ResultsStore(folder)
    records = store.study_records("scaling", RECORD_KEYS)
    run_scaling(config, records, workers=1, cache_dir=folder / "cache")
    yield config, records, folder
    store.close()
    patch.undo()


def test_scenario_lists_the_sizes_and_the_solvers():
    config = scaling_config()
    assert config.groups[0].names() == ["T100R10", "T200R20", "T500R50", "T1000R100", "T2000R200", "T5000R500",
                                        "T10000R1000"]
    names = {e.name for e in config.solvers}
    assert {"auction", "auction-ls", "lrca", "cbba-warped", "lkh3-minmax", "ortools-minmax"} <= names
    assert (config.max_tasks, config.max_distance_m) == (15, 15000.0)


def test_every_size_has_both_builds_with_memory(study):
    _, records, _ = study
    builds = [r for r in records.items if r["kind"] == "matrix"]
    assert sorted((r["instance"], r["planner"]) for r in builds) == [
        ("T10R2", "exact"), ("T10R2", "ovs"), ("T16R3", "exact"), ("T16R3", "ovs")]
    for r in builds:
        assert not r["cached"] and r["n_pairs"] == r["robots"] * r["tasks"] * 2 + r["tasks"] * (r["tasks"] - 1)
        assert 0 < r["build_time_s"] <= r["wall_s"] and r["peak_rss_mb"] >= r["baseline_rss_mb"] > 0


def test_a_failing_solver_is_skipped_at_the_larger_sizes(study):
    config, records, _ = study
    rows = {(r["instance"], r["solver"], r["matrices"]): r for r in solve_records(records, "scaling", config)}
    assert rows[("T10R2", "raising", "ovs")]["status"] == "crashed"
    skipped = rows[("T16R3", "raising", "ovs")]
    assert skipped["status"] == "skipped" and skipped["reason"] == "crashed at T10R2"
    for spec in ("T10R2", "T16R3"):
        assert rows[(spec, "auction", "ovs")]["status"] == "ok"
        assert rows[(spec, "auction", "ovs")]["solve_peak_rss_mb"] > 0
        assert (spec, "auction", "exact") in rows and (spec, "cbba-warped", "exact") in rows


def test_both_plans_are_evaluated_on_the_exact_lengths(study):
    config, records, folder = study
    pmap = load_map("large")
    instance = draw_instance(pmap, "T16R3", derive_seed(pmap.name, "T16R3", 0))
    exact = build_cost_matrices(pmap, instance, "exact", cache_dir=folder / "cache")
    ovs = build_cost_matrices(pmap, instance, "ovs", cache_dir=folder / "cache")
    assert exact.cached and ovs.cached
    from mrtpp.core.problem import Problem

    problem = Problem.from_matrices("T16R3-t0", instance.robots, instance.tasks, ovs.C_rt, ovs.C_t, ovs.C_tr)
    on_exact = exact_problem(problem, exact)
    solves = solve_records(records, "scaling", config)
    for record in solves:
        if record["instance"] == "T16R3" and record["solver"] == "auction":
            expected = evaluate(on_exact, Solution(record["routes"])).max_distance_m
            assert record["exact_max_distance_m"] == expected
    table = comparison_table(solves)
    row = table[(table["instance"] == "T16R3") & (table["solver"] == "auction")].iloc[0]
    assert row["difference_pct"] == pytest.approx(100 * (row["ovs_planned_km"] / row["exact_planned_km"] - 1))


def test_rerun_resumes_without_new_records(study):
    config, records, folder = study
    before = len(records.items)
    with ResultsStore(folder) as store:
        again = store.study_records("scaling", RECORD_KEYS)
        assert len(again.items) == before
        run_scaling(config, again, workers=1, cache_dir=folder / "cache")
        assert len(again.items) == before


def test_outputs_have_the_table_columns_and_gaps(study):
    config, records, folder = study
    solves = solve_records(records, "scaling", config)
    written = write_scaling(folder, records.items, solves, [], records.find(kind="provenance"), "mrtpp test")
    assert {path.name for path in written} == {"scaling.csv", "scaling.md", "scaling.png",
                                               "matrices-ovs-vs-exact.csv", "matrices-ovs-vs-exact.md"}
    with open(folder / "scaling.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert {"tasks", "robots", "solver", "time_s_mean", "dist_km_mean", "gap_pct_mean",
            "gap_best_known_pct_mean", "status"} <= set(rows[0])
    table = scaling_table(solves, records.items)
    ok = table[table["status"] == "ok"]
    assert (ok["gap_pct_mean"] >= -1e-9).all() and (ok["gap_best_known_pct_mean"] >= -1e-9).all()
    assert (ok.groupby("instance")["gap_best_known_pct_mean"].min().abs() < 1e-9).all()


def test_past_the_ovs_size_only_exact_matrices_are_built_and_solved(tmp_path, monkeypatch):
    import mrtpp.experiments.scaling as scaling

    monkeypatch.setattr(scaling, "OVS_MAX_TASKS", 10)
    config = replace(load_config("scaling"), groups=(Group.of("", instances=["T10R2", "T16R3"]),), time_limit_s=60.0,
                     solvers=(SolverEntry("auction", "auction"),))
    assert scaling.size_config(config, "T10R2").planner == "ovs"
    assert scaling.size_config(config, "T16R3").planner == "exact"
    with ResultsStore(tmp_path) as store:
        records = store.study_records("scaling", RECORD_KEYS)
        run_scaling(config, records, workers=1, cache_dir=tmp_path / "cache")
        builds = sorted((r["instance"], r["planner"]) for r in records.items if r["kind"] == "matrix")
        assert builds == [("T10R2", "exact"), ("T10R2", "ovs"), ("T16R3", "exact")]
        solves = {(r["instance"], r["matrices"]) for r in solve_records(records, "scaling", config)}
        assert solves == {("T10R2", "ovs"), ("T10R2", "exact"), ("T16R3", "exact")}
        problems = {r["instance"]: r for r in records.items if r["kind"] == "problem"}
        assert problems["T16R3"]["matrices"] == "exact"
        assert all(r["problem_peak_rss_mb"] > 0 and r["coordinator_rss_mb"] > 0 for r in problems.values())


def test_growth_exponent_recovers_a_power_law():
    tasks = np.array([100.0, 200.0, 500.0, 1000.0])
    assert growth_exponent(tasks, 3e-6 * tasks**2.5) == pytest.approx(2.5)
    assert np.isnan(growth_exponent(tasks[:1], tasks[:1]))
