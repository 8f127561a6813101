"""The Fig. 3 path experiment: configuration, summary CSV, restart, and the paper's timeout rule.

The experiment (``mrtpp.experiments.paths``) returns the summary; its report (``mrtpp.report.paths``) writes it out,
as ``mrtpp reproduce paths`` does.
"""

from __future__ import annotations

import itertools
import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from mrtpp.harness import queries
from mrtpp.experiments.paths import SUMMARY_COLUMNS, load_paths_config, run_paths_experiment, stored_raw, summarise_paths
from mrtpp.store.results import ResultsStore
from mrtpp.harness.queries import CASE_COLUMNS, case_summaries, plan_cases, timed_queries
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map
from mrtpp.planning.cases import load_path_cases
from mrtpp.report.paths import write_paths_report

SCENARIO = """
name = "paths-test"
tests = 4
seed = 3
time_limit_ms = {limit}
penalty_m = 3499.99
planners = ["ovs", "exact", "astar", "jps", "rrtstar"]

[[maps]]
env = "small"
map = "small"
robot_radius_m = 0.25
[maps.settings]
astar = {{ resolution_m = 0.25 }}
jps = {{ resolution_m = 0.25 }}
rrtstar = {{ step_m = 1.0 }}
"""


def _config(tmp_path, limit: float = 1499.99, **overrides):
    path = tmp_path / "paths.toml"
    path.write_text(SCENARIO.format(limit=limit))
    return load_paths_config(path, **overrides)


def test_experiment_writes_the_summary_and_restarts(tmp_path):
    config = _config(tmp_path)
    calls = []
    table = run_paths_experiment(config, tmp_path / "results", tests=3,
                                 progress=lambda label, done, total: calls.append((label, done, total)))
    assert not (tmp_path / "results" / "paths.csv").exists()  # the experiment writes its raw results only
    write_paths_report(table, tmp_path / "results", config)
    csv = pd.read_csv(tmp_path / "results" / "paths.csv")
    assert list(csv.columns) == SUMMARY_COLUMNS
    assert list(csv["planner"]) == ["ovs", "exact", "astar", "jps", "rrtstar"]
    assert (csv["tests"] == 3).all() and (csv["env"] == "small").all()
    assert (csv["collisions"] == 0).all()
    exact = csv.set_index("planner").loc["exact"]
    assert exact["failures"] == 0
    assert abs(exact["over_optimum_pct_mean"]) < 1e-6
    assert np.allclose(csv["length_m_mean"], table["length_m_mean"], rtol=1e-4)
    assert (tmp_path / "results" / "paths.md").read_text().count("| astar |") == 1
    assert (tmp_path / "results" / "paths.png").stat().st_size > 0
    assert ("small/astar", 3, 3) in calls and ("small/astar", 0, 3) in calls

    cases_file = tmp_path / "results" / "paths" / "small-cases.json"
    cases = load_path_cases(cases_file, load_map("small"))
    assert len(cases.starts) == 3 and cases.robot_radius_m == 0.25
    with ResultsStore(tmp_path / "results") as store:
        before = store.study_records("paths").items
    assert sorted((r["kind"], r.get("planner")) for r in before) == sorted(
        [("pairs", None)] + [("queries", name) for name in ("ovs", "exact", "astar", "jps", "rrtstar")])
    calls.clear()
    again = run_paths_experiment(config, tmp_path / "results", tests=3,
                                 progress=lambda label, done, total: calls.append((label, done, total)))
    with ResultsStore(tmp_path / "results") as store:
        assert store.study_records("paths").items == before  # nothing rerun, nothing rewritten
    assert ("small/astar", 0, 3) not in calls and ("small/astar", 3, 3) in calls
    pd.testing.assert_frame_equal(again, table)  # a resumed run summarises the same stored tables


def test_tiny_time_limit_scores_every_query_as_a_failure(tmp_path):
    config = _config(tmp_path, limit=1e-6)
    table = run_paths_experiment(config, tmp_path / "results", tests=2)
    assert (table["failures"] == 2).all()
    assert np.allclose(table["length_m_mean"], 3499.99)
    with ResultsStore(tmp_path / "results") as store:
        raw = stored_raw(config, store.study_records("paths"))["small"]
    for name in ("astar", "rrtstar"):
        assert set(raw[name]["status"]) == {"timeout"}


def test_map_override_loads_the_papers_map(tmp_path, shared_dir):
    paper = shared_dir / "data" / "paper-small-map.json"
    config = _config(tmp_path, map_overrides={"small": str(paper)})
    table = run_paths_experiment(config, tmp_path / "results", tests=2)
    assert (table["collisions"] == 0).all()
    cases = json.loads((tmp_path / "results" / "paths" / "small-cases.json").read_text())
    assert cases["map"] == str(paper)


def test_builtin_scenario_covers_the_papers_three_maps():
    config = load_paths_config("paths")
    assert [m.env for m in config.maps] == ["small", "medium", "large"]
    assert [m.settings["astar"]["resolution_m"] for m in config.maps] == [0.25, 0.5, 5.0]
    assert config.tests == 1000 and config.time_limit_ms == 1499.99 and config.penalty_m == 3499.99


def test_bad_scenarios_are_input_errors(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('tests = 3\nfoo = 1\n[[maps]]\nenv = "a"\nmap = "small"\n')
    with pytest.raises(InputError, match="unknown key 'foo'"):
        load_paths_config(path)
    path.write_text('planners = ["nope"]\n[[maps]]\nenv = "a"\nmap = "small"\n')
    with pytest.raises(InputError, match="unknown path planner 'nope'"):
        load_paths_config(path)
    with pytest.raises(InputError, match="no such env"):
        _config(tmp_path, map_overrides={"huge": "small"})


class FakeClock:
    """A ``perf_counter`` that only moves when told to, so the test reads exact durations."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def perf_counter(self) -> float:
        return self.now_s


class CountingPlanner:
    """Records every query (each takes 5 ms of ``clock``, finds no path) and reports the calls so far as its
    expansions."""

    def __init__(self, clock: FakeClock) -> None:
        self.calls = []
        self.last_expansions = None
        self.clock = clock

    def plan(self, start, goal):
        self.calls.append((float(start[0]), float(goal[0])))
        self.clock.now_s += 0.005
        self.last_expansions = len(self.calls)
        return None


def test_timed_queries_warm_up_once_then_time_each_plan_call_alone(monkeypatch):
    clock = FakeClock()
    monkeypatch.setattr(queries, "time", clock)
    planner = CountingPlanner(clock)
    starts = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    timed = timed_queries(planner, starts, starts + 10.0)
    assert planner.calls == [(1.0, 11.0)]  # the untimed warm-up on the first pair, before any query is asked for
    seen = []
    for query in timed:
        clock.now_s += 0.05  # what the caller does between queries (the audit) is outside the clock
        seen.append(query)
    assert planner.calls == [(1.0, 11.0), (1.0, 11.0), (2.0, 12.0), (3.0, 13.0)]
    assert [q.case for q in seen] == [0, 1, 2] and all(q.path is None for q in seen)
    assert [q.time_ms for q in seen] == pytest.approx([5.0, 5.0, 5.0])  # each plan call alone
    assert [q.expansions for q in seen] == [2, 3, 4]  # read after each timed call
    assert all(q.encoder_ms is None for q in seen)  # the contract's default: not measured


def test_the_experiment_and_mrtpp_paths_time_queries_with_the_one_loop(tmp_path, monkeypatch):
    ticks = itertools.count(step=0.25)  # every clock reading 0.25 s after the last: each query takes 250 ms
    monkeypatch.setattr(queries, "time", SimpleNamespace(perf_counter=lambda: next(ticks)))
    config = _config(tmp_path)
    run_paths_experiment(config, tmp_path / "results", tests=2)
    with ResultsStore(tmp_path / "results") as store:
        stored = stored_raw(config, store.study_records("paths"))["small"]
    for name in config.planners:
        raw = stored[name]
        assert list(raw["time_ms"]) == [250.0, 250.0] and set(raw["status"]) == {"ok"}, name
    pmap = load_map("small")
    cases = load_path_cases(tmp_path / "results" / "paths" / "small-cases.json", pmap)
    calls = []
    rows = plan_cases(pmap, cases, ["ovs", "exact"], progress=lambda *call: calls.append(call))
    assert list(rows[0]) == CASE_COLUMNS
    assert [(r["case"], r["planner"], r["time_ms"]) for r in rows] == [
        (0, "ovs", "250.0000"), (1, "ovs", "250.0000"), (0, "exact", "250.0000"), (1, "exact", "250.0000")]
    assert calls == [("ovs", 0, 2), ("ovs", 1, 2), ("ovs", 2, 2), ("exact", 0, 2), ("exact", 1, 2), ("exact", 2, 2)]
    lines = case_summaries(rows, ["ovs", "exact"])
    assert lines[0].startswith("ovs    2 cases: median 250.000 ms, mean 250.000 ms, mean length ")
    assert lines[1].endswith("0 failed, 0 colliding")


def test_upgrade_moves_the_per_map_tables_of_an_earlier_run_into_the_store(tmp_path):
    from mrtpp.experiments.paths import _pairs_hash, _planner_hash, _planner_kwargs
    from mrtpp.store.upgrade import upgrade_folder

    config = _config(tmp_path)
    table = run_paths_experiment(config, tmp_path / "new", tests=2)
    with ResultsStore(tmp_path / "new") as store:
        records = store.study_records("paths").items
    old = tmp_path / "old" / "paths"  # the layout earlier versions wrote
    old.mkdir(parents=True)
    pairs = next(r for r in records if r["kind"] == "pairs")
    (old / "small-cases.json").write_text(json.dumps(pairs["cases"]))
    meta = {"pairs": pairs["pairs_hash"], "planners": {}}
    for record in records:
        if record["kind"] == "queries":
            pd.DataFrame(record["columns"]).to_csv(old / f"small-{record['planner']}.csv", index=False)
            meta["planners"][record["planner"]] = record["planner_hash"]
    (old / "small.json").write_text(json.dumps(meta))
    entry = config.maps[0]
    assert pairs["pairs_hash"] == _pairs_hash(entry, load_map(entry.map), config, 2)
    assert meta["planners"]["astar"] == _planner_hash(pairs["pairs_hash"], "astar",
                                                      _planner_kwargs("astar", entry, config), config)
    lines = upgrade_folder(tmp_path / "old")
    assert "6 records" in lines[0]
    assert sorted(p.name for p in old.iterdir()) == ["small-cases.json"]
    with ResultsStore(tmp_path / "old") as store:
        converted = stored_raw(config, store.study_records("paths"))
    pd.testing.assert_frame_equal(summarise_paths(converted, config.penalty_m), table)
