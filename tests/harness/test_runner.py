"""The benchmark harness end to end: outputs, failure isolation, resume after SIGKILL, Dask = local."""

import csv
import os
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace

import pytest

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, Group, SolverEntry, load_config, solver_entries
from mrtpp.harness.executors import DaskExecutor, LocalExecutor
from mrtpp.experiments.grid import run_grid
from mrtpp.store.results import ResultsStore
from mrtpp.core.errors import InputError
from mrtpp.core.stopping import StoppingRule
from mrtpp.report.build import build_report
from mrtpp.report.tables import COLUMNS
from repo_paths import REPO

TEST_SOLVERS = {name: f"tests.solvers_for_tests:{cls}" for name, cls in [
    ("sleepy", "SleepySolver"), ("slow", "SlowSolver"), ("segfault", "SegfaultSolver"),
    ("raising", "RaisingSolver"), ("forgetful", "ForgetfulSolver"), ("cold-cache", "ColdCacheSolver"),
    ("restless", "RestlessSolver")]}


def small_config(solvers, **changes) -> BenchConfig:
    config = BenchConfig(name="test", groups=(Group.of("g", instances=["T8R2", "T12R3"]),), solvers=tuple(solvers),
                         trials=2, time_limit_s=30.0, grace_s=1.0, budget_s=1.0)
    return replace(config, **changes)


@pytest.fixture
def test_solvers(monkeypatch):
    for name, target in TEST_SOLVERS.items():
        monkeypatch.setitem(registry.TASK_SOLVERS, name, target)


def test_smoke_grid_with_every_registered_solver(tmp_path):
    config = small_config(solver_entries("all"))
    summary = run_grid(config, tmp_path, LocalExecutor(2), workers=2)
    expected = 2 * 2 * len(registry.TASK_SOLVERS)
    assert summary.runs == expected and summary.skipped == 0
    with ResultsStore(tmp_path) as store:
        rows = store.rows()
    assert len(rows) == expected
    for row in rows:  # the paper profile of CBBA may cycle: a timeout row, stopped at the repeat
        cycled = row["solver"] == "cbba" and row["status"] == "timeout" and row["info"]["stopped_by"] == "repeat"
        # HiGHS returns up to about 1 s after its interrupt, past a 1 s budget: the budget rule scores it so
        late = (row["solver"] == "optimal" and row["status"] == "timeout"
                and "over its 1 s search budget" in row["error"])
        assert row["status"] in ("ok", "infeasible") or cycled or late, row
    written = build_report("test", config, rows, tmp_path)
    table = list(csv.DictReader((tmp_path / "test.csv").open()))
    assert list(table[0]) == COLUMNS and len(table) == 2 * len(registry.TASK_SOLVERS)
    assert "**" in (tmp_path / "test.md").read_text()
    assert (tmp_path / "test.png").stat().st_size > 0 and (tmp_path / "test-routes.png").stat().st_size > 0
    assert (tmp_path / "test-tradeoff.png").stat().st_size > 0
    assert len(written) == 5
    again = run_grid(config, tmp_path, LocalExecutor(2), workers=2)
    assert again.runs == 0 and again.skipped == expected


def test_timeouts_crashes_and_invalid_routes_are_recorded(tmp_path, test_solvers):
    names = ["auction", "slow", "segfault", "raising", "forgetful"]
    config = small_config([SolverEntry(n, n) for n in names], groups=(Group.of("g", instances=["T8R2"]),), trials=1,
                          time_limit_s=1.5, grace_s=0.5, budget_s=1.0)
    begin = time.monotonic()
    run_grid(config, tmp_path, LocalExecutor(2), workers=2)
    assert time.monotonic() - begin < 60  # liveness: the slow solver did not stall the grid
    with ResultsStore(tmp_path) as store:
        rows = {r["solver"]: r for r in store.rows()}
    assert rows["auction"]["status"] == "ok"
    assert rows["slow"]["status"] == "timeout"
    assert rows["slow"]["solve_time_s"] == 1.5 and rows["slow"]["max_distance_m"] == 30000.0
    assert rows["segfault"]["status"] == "crashed" and "signal 11" in rows["segfault"]["error"]
    assert rows["raising"]["status"] == "crashed" and "deliberate failure" in rows["raising"]["error"]
    assert rows["forgetful"]["status"] == "infeasible"
    assert rows["forgetful"]["max_distance_m"] == 30000.0  # a task left out: no comparable length
    assert any("task 0" in v for v in rows["forgetful"]["violations"])


def test_resume_after_sigkill_loses_nothing_and_repeats_nothing(tmp_path):
    scenario = tmp_path / "resume.toml"
    scenario.write_text('name = "resume"\ntrials = 3\ntime_limit_s = 30\nbudget_s = 1\n'
                        '[[groups]]\nname = "g"\ninstances = ["T6R2", "T9R3"]\n'
                        '[[solvers]]\nname = "sleepy"\n[[solvers]]\nname = "auction"\n')
    results = tmp_path / "results"
    env = {**os.environ, "MRTPP_SOLVERS": ",".join(f"{k}={v}" for k, v in TEST_SOLVERS.items())}
    command = [sys.executable, "-m", "mrtpp", "reproduce", str(scenario), "--results", str(results), "--workers", "1"]
    coordinator = subprocess.Popen(command, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    database = results / "runs.sqlite"
    stored_before = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            with sqlite3.connect(f"file:{database}?mode=ro", uri=True) as db:
                stored_before = db.execute("SELECT instance, trial, solver, finished_at FROM runs").fetchall()
        except sqlite3.OperationalError:  # the store is not there yet, or its table is being created
            pass
        if len(stored_before) >= 3:
            break
        time.sleep(0.1)
    coordinator.send_signal(signal.SIGKILL)
    coordinator.wait()
    assert 3 <= len(stored_before) < 12
    finished = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    with sqlite3.connect(database) as db:
        after = db.execute("SELECT instance, trial, solver, finished_at FROM runs").fetchall()
    keys = [row[:3] for row in after]
    assert len(keys) == len(set(keys)) == 2 * 3 * 2
    assert set(stored_before) <= set(after)  # rows stored before the kill were not run again


def test_dask_cluster_stores_the_same_routes_as_local(tmp_path):
    distributed = pytest.importorskip("distributed")
    config = small_config([SolverEntry("auction", "auction"), SolverEntry("lrca", "lrca")])
    run_grid(config, tmp_path / "local", LocalExecutor(2), workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        executor = DaskExecutor(cluster.scheduler_address)
        try:
            run_grid(config, tmp_path / "dask", executor, workers=2)
        finally:
            executor.close()
    routes = {}
    for where in ("local", "dask"):
        with ResultsStore(tmp_path / where) as store:
            routes[where] = {(r["instance"], r["trial"], r["solver"]): (r["status"], r["routes"]) for r in store.rows()}
    assert routes["local"] == routes["dask"] and len(routes["local"]) == 8


def test_scenario_files_load():
    for name in ("bench", "smoke"):
        config = load_config(name)
        assert config.groups and config.solvers and config.budget_s < config.time_limit_s


def test_bad_scenario_is_an_input_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("trials = [")
    with pytest.raises(InputError, match="bad.toml"):
        load_config(bad)
    bad.write_text('[[groups]]\ninstances = ["banana"]\n[[solvers]]\nname = "auction"\n')
    with pytest.raises(InputError, match="banana"):
        load_config(bad)


def test_estimate_uses_stored_runs_then_budgets_then_limits(test_solvers):
    from mrtpp.harness.estimate import estimate_seconds

    config = small_config([SolverEntry("auction", "auction"), SolverEntry("ortools-minmax", "ortools-minmax"),
                           SolverEntry("sleepy", "sleepy")], groups=(Group.of("g", instances=["T8R2", "T16R2"]),),
                          trials=1)
    stored = [{"instance": "T8R2", "trial": 5, "solver": "auction", "config_hash": "old", "solve_time_s": 0.5}]
    likely, worst, pending = estimate_seconds(config, stored)
    assert pending == 6 and worst == 6 * config.time_limit_s
    # auction: 0.5 s on T8R2, twice that on T16R2; ortools-minmax: its 1 s budget; sleepy: the 30 s limit
    assert likely == pytest.approx(0.5 + 1.0 + 2 * 1.0 + 2 * 30.0)
    here = [{**stored[0], "trial": 0, "config_hash": config.config_hash(config.solvers[0]), "concurrent_solves": 2}]
    assert estimate_seconds(config, here)[2] == 5
    assert estimate_seconds(config, here, lambda row: row["concurrent_solves"] > 1)[2] == 6  # to run again


def test_a_solve_past_its_limit_is_a_timeout_even_when_it_answered(tmp_path, test_solvers):
    config = small_config([SolverEntry("sleepy", "sleepy"), SolverEntry("auction", "auction")],
                          groups=(Group.of("g", instances=["T8R2"]),), trials=1, time_limit_s=0.2, grace_s=5.0,
                          budget_s=0.1)
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        rows = {r["solver"]: r for r in store.rows()}
    sleepy = rows["sleepy"]
    assert sleepy["status"] == "timeout" and sleepy["solve_time_s"] == 0.2 and sleepy["max_distance_m"] == 30000.0
    assert sleepy["info"]["measured_solve_time_s"] >= 0.4 and "over the 0.2 s limit" in sleepy["error"]
    assert rows["auction"]["status"] == "ok"


def test_short_solves_are_timed_as_the_median_of_repeated_calls(test_solvers):
    from mrtpp.harness.isolation import REPEAT_CALLS, solve_once
    from mrtpp.experiments.grid import pending_jobs

    config = small_config([SolverEntry("auction", "auction")], groups=(Group.of("g", instances=["T8R2"]),), trials=1)
    problem = pending_jobs(config, set(), cache_dir=None, workers=1)[0].problem
    outcome = solve_once(problem, "auction", {}, StoppingRule(30.0), 0)
    info = outcome.info
    assert outcome.status == "returned" and info["timed_calls"] == REPEAT_CALLS
    assert info["first_call_s"] > 0 and "timing" not in info
    outcome = solve_once(problem, "restless", {}, StoppingRule(30.0), 0)
    info = outcome.info
    assert info["timed_calls"] == 1 and outcome.solve_time_s == info["first_call_s"]
    assert "other routes" in info["timing"]
    assert outcome.routes == [[1, 3, 5, 7], [0, 2, 4, 6]]  # the first call's routes


def test_plan_times_its_solve_as_a_benchmark_child_does(tmp_path, test_solvers):
    import json

    from mrtpp.harness.isolation import REPEAT_CALLS, solve_once
    from mrtpp.harness.plan import SolveFailed, plan_problem
    from mrtpp.experiments.grid import pending_jobs
    from mrtpp.core.problem import problem_to_dict

    config = small_config([SolverEntry("auction", "auction")], groups=(Group.of("g", instances=["T8R2"]),), trials=1)
    problem = pending_jobs(config, set(), cache_dir=None, workers=1)[0].problem
    path = tmp_path / "problem.json"
    path.write_text(json.dumps(problem_to_dict(problem)))
    planned = plan_problem(path, "auction")
    child = solve_once(problem, "auction", {}, StoppingRule(600.0), 0)
    assert planned.solution.routes == child.routes and planned.evaluation.feasible
    assert planned.solution.info["timed_calls"] == child.info["timed_calls"] == REPEAT_CALLS  # the median of seven
    assert planned.document["solve_time_s"] == planned.solve_time_s > 0
    restless = plan_problem(path, "restless")  # other routes on a repeated call: the first call alone counts
    info = restless.solution.info
    assert info["timed_calls"] == 1 and restless.solve_time_s == info["first_call_s"]
    with pytest.raises(SolveFailed, match="solver 'raising' failed on .*: RuntimeError: deliberate failure"):
        plan_problem(path, "raising")


def test_a_timing_grid_runs_one_solve_at_a_time_unless_told_and_says_so():
    from mrtpp.harness.executors import TIMING_WORKERS, make_executor

    executor, cores, note = make_executor(None, None)
    assert executor.workers == TIMING_WORKERS == 1 and note is None and cores >= 1
    executor, _, note = make_executor(2, None)
    assert executor.workers == 2 and note.startswith("--workers 2: 2 solves at a time share this machine's")
    executor, cores, note = make_executor(None, None, timing=False)
    assert executor.workers == cores and note is None
    with pytest.raises(InputError, match="--workers 0: needs at least one worker"):
        make_executor(0, None)


def test_kernels_are_compiled_before_the_first_timed_run(tmp_path, test_solvers):
    # the first warm-up takes 2 s, past the 0.5 s limit plus grace: it must happen outside the runs
    entry = SolverEntry("cold-cache", "cold-cache", {"cache_file": str(tmp_path / "kernels")})
    config = small_config([entry], groups=(Group.of("g", instances=["T8R2"]),), trials=2, time_limit_s=0.5, grace_s=0.5,
                          budget_s=0.1)
    run_grid(config, tmp_path, LocalExecutor(1), workers=1)
    with ResultsStore(tmp_path) as store:
        rows = store.rows()
    assert len(rows) == 2 and all(r["status"] in ("ok", "infeasible") for r in rows)  # routes came back in time


@pytest.mark.parametrize("workers", [1, 2])
def test_every_row_records_how_many_solves_ran_at_once(tmp_path, test_solvers, workers):
    config = small_config([SolverEntry("sleepy", "sleepy")], groups=(Group.of("g", instances=["T8R2"]),), trials=2)
    run_grid(config, tmp_path, LocalExecutor(workers), workers=1)
    with ResultsStore(tmp_path) as store:
        assert [r["concurrent_solves"] for r in store.rows()] == [workers, workers]


def test_an_instance_listed_in_two_groups_is_solved_once(tmp_path):
    from mrtpp.experiments.grid import pending_jobs

    config = small_config([SolverEntry("auction", "auction")],
                          groups=(Group.of("a", instances=["T8R2"]), Group.of("b", instances=["T8R2"])), trials=2)
    jobs = pending_jobs(config, set(), cache_dir=None, workers=1)
    assert sorted((job.instance, job.trial) for job in jobs) == [("T8R2", 0), ("T8R2", 1)]
