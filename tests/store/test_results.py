"""The results store: grid identities, one coordinator at a time, damaged stores, schema upgrade, retries."""

import json
import os
import sqlite3
import subprocess
import sys
from dataclasses import replace

import pytest

from mrtpp.core import registry
from mrtpp.harness.config import (BenchConfig, Group, SolverEntry, config_to_dict, grid_name, load_config,
                                with_overrides)
from mrtpp.harness.executors import LocalExecutor
from mrtpp.experiments.grid import run_grid
from mrtpp.store.results import SCHEMA_VERSION, CoordinatorLock, ResultsStore, _schema0_config_hash, upgrade_store
from mrtpp.core.errors import InputError
from repo_paths import REPO


def small_config(**changes) -> BenchConfig:
    config = BenchConfig(name="test", groups=(Group.of("g", instances=["T6R2"]),),
                         solvers=(SolverEntry("auction", "auction"),), trials=1, time_limit_s=30.0, grace_s=1.0,
                         budget_s=1.0)
    return replace(config, **changes)


def test_grid_names_say_what_differs_from_the_scenario():
    defaults = replace(load_config("bench"), name="bench-T200R50")
    assert grid_name(defaults, defaults) == "bench-T200R50"
    assert grid_name(replace(defaults, trials=7, solvers=defaults.solvers[:1]), defaults) == "bench-T200R50"
    other, _ = with_overrides(defaults, map="small", time_limit_s=60.0)
    assert grid_name(other, defaults) == "bench-T200R50-small-limit60s"
    assert grid_name(replace(defaults, budget_s=3.0), defaults) == "bench-T200R50-budget3s"
    assert grid_name(replace(defaults, max_distance_m=12000.0), defaults) == "bench-T200R50-dmax12km"


def test_a_budget_that_was_not_given_is_fitted_under_the_limit():
    defaults = load_config("bench")
    fitted, note = with_overrides(defaults, time_limit_s=5.0)
    assert fitted.budget_s == pytest.approx(4.0) and "4 s" in note
    kept, note = with_overrides(defaults, time_limit_s=60.0)
    assert kept.budget_s == defaults.budget_s and note is None
    with pytest.raises(InputError, match="budget_s"):
        with_overrides(defaults, time_limit_s=5.0, budget_s=5.0)


def test_identity_follows_results_not_trials_or_solvers():
    config = small_config()
    assert config.identity() == replace(config, trials=9, solvers=()).identity()
    for change in ({"time_limit_s": 20.0}, {"budget_s": 2.0}, {"penalty_m": 1.0}, {"map": "small"},
                   {"max_tasks": 3}, {"planner": "exact"}):
        assert replace(config, **change).identity() != config.identity(), change


def test_a_grid_with_the_same_name_and_other_settings_gets_its_own_name(tmp_path):
    first, second = small_config(), small_config(time_limit_s=20.0)
    with ResultsStore(tmp_path) as store:
        assert store.claim_grid("g", config_to_dict(first), first.identity()) == "g"
        assert store.claim_grid("g", config_to_dict(first), first.identity()) == "g"
        other = store.claim_grid("g", config_to_dict(second), second.identity())
        assert other == f"g-{second.identity()[:6]}"
        assert set(store.grids()) == {"g", other} and store.grids()["g"]["time_limit_s"] == 30.0


@pytest.mark.parametrize("content, needle", [
    (b"this is not a database at all" * 100, "not a readable mrtpp results store"),
    (None, "not a readable mrtpp results store"),  # a truncated copy of a real store
])
def test_a_damaged_store_is_one_input_error(tmp_path, content, needle):
    if content is None:
        with ResultsStore(tmp_path / "good") as store:
            store.add({"instance": "T1R1", "trial": 0, "solver": "x", "config_hash": "h", "status": "ok",
                       "info": {"note": "x" * 20000}})
        content = (tmp_path / "good" / "runs.sqlite").read_bytes()[:6000]
    (tmp_path / "runs.sqlite").write_bytes(content)
    with pytest.raises(InputError, match=needle) as caught:
        ResultsStore(tmp_path).rows()
    assert "\n" not in str(caught.value)
    assert (tmp_path / "runs.sqlite").read_bytes() == content


def test_a_store_of_a_newer_schema_is_refused(tmp_path):
    ResultsStore(tmp_path).close()
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:
        db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(InputError, match="newer mrtpp"):
        ResultsStore(tmp_path)


def _schema0_store(tmp_path, config: BenchConfig) -> None:
    """A store as mrtpp wrote it before grid identities: no identity column, user_version 0."""
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with sqlite3.connect(tmp_path / "runs.sqlite") as db:
        for entry in config.solvers:
            db.execute("UPDATE runs SET config_hash = ? WHERE solver = ?",
                       (_schema0_config_hash(config, entry), entry.label))
        for column in ("problem_hash", "concurrent_solves"):  # added with schema 1
            db.execute(f"ALTER TABLE runs DROP COLUMN {column}")
        db.execute("DROP TABLE best_known")
        db.execute("DROP TABLE grids")
        db.execute("CREATE TABLE grids (name TEXT PRIMARY KEY, config TEXT NOT NULL)")
        db.execute("INSERT INTO grids VALUES (?, ?)", (config.name, json.dumps(config_to_dict(config))))
        db.execute("PRAGMA user_version = 0")


def test_a_schema0_store_names_the_upgrade_command_and_the_upgrade_keeps_its_runs(tmp_path):
    config = small_config(solvers=(SolverEntry("auction", "auction"), SolverEntry("lrca", "lrca")))
    _schema0_store(tmp_path, config)
    with pytest.raises(InputError, match="mrtpp store upgrade"):
        ResultsStore(tmp_path)
    assert upgrade_store(tmp_path) == (1, 2)
    with ResultsStore(tmp_path) as store:
        assert store.done_keys() == {("T6R2", 0, e.label, config.config_hash(e)) for e in config.solvers}
        assert set(store.grids()) == {"test"}
    assert run_grid(config, tmp_path, LocalExecutor(1), workers=1).runs == 0  # nothing is run again
    with pytest.raises(InputError, match="nothing to convert"):
        upgrade_store(tmp_path)


def test_a_second_coordinator_is_refused_and_writes_nothing(tmp_path):
    run_grid(small_config(), tmp_path, LocalExecutor(1), workers=1)
    before = (tmp_path / "runs.sqlite").read_bytes()
    holder = CoordinatorLock(tmp_path).__enter__()
    try:
        with pytest.raises(InputError, match="in use by another mrtpp run"), CoordinatorLock(tmp_path):
            pass
        result = subprocess.run([sys.executable, "-m", "mrtpp", "bench", "T6R2", "--trials", "1", "--solvers",
                                 "auction", "--results", str(tmp_path)], capture_output=True, text=True, cwd=REPO,
                                timeout=300)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert f"pid {os.getpid()}" in result.stderr
        assert (tmp_path / "runs.sqlite").read_bytes() == before
    finally:
        holder.__exit__(None, None, None)
    with CoordinatorLock(tmp_path):
        pass  # released with the first one


def test_a_forked_solver_does_not_keep_the_coordinator_lock(tmp_path):
    import multiprocessing
    import time

    context = multiprocessing.get_context("fork")
    started = context.Event()

    def solve():
        started.set()
        time.sleep(30)

    lock = CoordinatorLock(tmp_path).__enter__()
    solver = context.Process(target=solve)
    solver.start()
    assert started.wait(30)
    try:
        lock.__exit__(None, None, None)  # as when the coordinator dies with a solve still running
        with CoordinatorLock(tmp_path):  # the next run starts at once
            pass
    finally:
        solver.kill()
        solver.join()


def test_retry_failed_reruns_timeouts_and_crashes_only(tmp_path, monkeypatch):
    monkeypatch.setitem(registry.TASK_SOLVERS, "flaky", "tests.solvers_for_tests:RaisingSolver")
    monkeypatch.setitem(registry.TASK_SOLVERS, "forgetful", "tests.solvers_for_tests:ForgetfulSolver")
    config = small_config(solvers=(SolverEntry("flaky", "flaky"), SolverEntry("forgetful", "forgetful"),
                                   SolverEntry("auction", "auction")))
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        before = {r["solver"]: r for r in store.rows()}
    assert before["flaky"]["status"] == "crashed" and before["forgetful"]["status"] == "infeasible"
    assert run_grid(config, tmp_path, LocalExecutor(1), workers=1).runs == 0  # a plain rerun skips failures too
    monkeypatch.setitem(registry.TASK_SOLVERS, "flaky", "tests.solvers_for_tests:SleepySolver")
    summary = run_grid(config, tmp_path, LocalExecutor(1), workers=1, redo_failed=True)
    assert summary.runs == 1
    with ResultsStore(tmp_path) as store:
        after = {r["solver"]: r for r in store.rows()}
    assert len(after) == 3
    assert after["flaky"]["status"] == "ok"
    assert after["forgetful"] == before["forgetful"] and after["auction"] == before["auction"]


def test_retry_shared_reruns_the_runs_that_shared_the_machine(tmp_path, monkeypatch):
    monkeypatch.setitem(registry.TASK_SOLVERS, "sleepy", "tests.solvers_for_tests:SleepySolver")
    config = small_config(solvers=(SolverEntry("sleepy", "sleepy"), SolverEntry("auction", "auction")))
    run_grid(config, tmp_path, LocalExecutor(2), workers=1)
    with ResultsStore(tmp_path) as store:
        before = store.rows()
    assert {r["concurrent_solves"] for r in before} == {2}
    assert run_grid(config, tmp_path, LocalExecutor(1), workers=1).runs == 0
    summary = run_grid(config, tmp_path, LocalExecutor(1), workers=1, redo_shared=True)
    assert summary.runs == len(before)
    with ResultsStore(tmp_path) as store:
        after = store.rows()
    assert len(after) == len(before) and {r["concurrent_solves"] for r in after} == {1}
    assert run_grid(config, tmp_path, LocalExecutor(1), workers=1, redo_shared=True).runs == 0


def test_numpy_values_in_a_solvers_info_are_stored_as_plain_json(tmp_path):
    import numpy as np

    with ResultsStore(tmp_path) as store:
        store.add({"instance": "T1R1", "trial": 0, "solver": "x", "config_hash": "h", "status": "ok",
                   "info": {"rounds": np.int64(3), "gap": np.float32(0.5), "loads": np.arange(2), "odd": {1, 2}}})
        info = json.loads(store._db.execute("SELECT info FROM runs").fetchone()[0])
    assert info == {"rounds": 3, "gap": 0.5, "loads": [0, 1], "odd": "{1, 2}"}


def test_a_run_of_some_solvers_or_fewer_trials_extends_the_stored_grid(tmp_path):
    whole = small_config(solvers=(SolverEntry("auction", "auction"), SolverEntry("lrca", "lrca")), trials=3,
                         groups=(Group.of("g", instances=["T6R2", "T8R2"]),))
    part = small_config(solvers=(SolverEntry("lrca", "lrca"), SolverEntry("auction-ls", "auction-ls")), trials=1,
                        groups=(Group.of("g", instances=["T8R2", "T10R2"]), Group.of("h", instances=["T6R3"])))
    with ResultsStore(tmp_path) as store:
        store.claim_grid("g", config_to_dict(whole), whole.identity())
        assert store.claim_grid("g", config_to_dict(part), part.identity()) == "g"
        stored = store.grids()["g"]
    assert [solver["label"] for solver in stored["solvers"]] == ["auction", "lrca", "auction-ls"]
    assert stored["trials"] == 3
    assert [(group["name"], group["instances"]) for group in stored["groups"]] == [
        ("g", ["T6R2", "T8R2", "T10R2"]), ("h", ["T6R3"])]
