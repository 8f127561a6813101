"""docs/cluster.md on a dask.distributed LocalCluster: its recipe (``examples/cluster_demo.py``), what a worker's
environment must hold, and how the store tells cluster rows from local ones."""

import csv
import json
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.harness.executors import DaskExecutor
from mrtpp.experiments.grid import run_grid
from mrtpp.store.results import ResultsStore
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.sources.scenario import load_instance
from repo_paths import REPO

distributed = pytest.importorskip("distributed")
EXAMPLES = REPO / "examples"


def test_the_recipe_puts_cluster_and_local_rows_in_one_grid(tmp_path):
    results = tmp_path / "results"
    run = subprocess.run([sys.executable, str(EXAMPLES / "cluster_demo.py"), "--results", str(results)], cwd=tmp_path,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    with sqlite3.connect(results / "runs.sqlite") as db:
        rows = db.execute("SELECT trial, solver, status, concurrent_solves, config_hash FROM runs").fetchall()
        grids = [name for (name,) in db.execute("SELECT name FROM grids")]
    assert grids == ["bench-T10R2"]
    assert sorted((trial, solver, status) for trial, solver, status, _, _ in rows) == [
        (0, "auction", "ok"), (0, "mine", "ok"), (1, "auction", "ok"), (1, "mine", "ok")]
    concurrent = {trial: {value for t, _, _, value, _ in rows if t == trial} for trial in (0, 1)}
    assert concurrent == {0: {None}, 1: {1}}  # solved on the cluster's workers / on this machine, one at a time
    assert len({(solver, key) for _, solver, _, _, key in rows}) == 2  # the same run keys either way
    table = {row["solver"]: row for row in csv.DictReader((results / "bench-T10R2.csv").open())}
    assert table["mine"]["trials"] == table["auction"]["trials"] == "2"
    assert "0 mine ok NULL" in run.stdout and "1 mine ok 1" in run.stdout


@pytest.fixture
def plain_workers(monkeypatch):
    """Two one-thread workers started without MRTPP_SOLVERS or MRTPP_PLANNERS, the examples on their path."""
    monkeypatch.delenv("MRTPP_SOLVERS", raising=False)
    monkeypatch.delenv("MRTPP_PLANNERS", raising=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [str(EXAMPLES), os.environ.get("PYTHONPATH")])))
    monkeypatch.syspath_prepend(str(EXAMPLES))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        yield cluster


def test_a_worker_without_mrtpp_solvers_crashes_the_plugins_runs(plain_workers, tmp_path, monkeypatch):
    monkeypatch.setitem(registry.TASK_SOLVERS, "mine", "my_solver:InsertionSolver")  # the coordinator's only
    config = BenchConfig(name="plugin", groups=(Group.of("", instances=["T6R2"]),),
                         solvers=(SolverEntry("mine", "mine"),), trials=1, time_limit_s=30.0, grace_s=1.0, budget_s=1.0)
    executor = DaskExecutor(plain_workers.scheduler_address)
    try:
        run_grid(config, tmp_path, executor, workers=1)
    finally:
        executor.close()
    with ResultsStore(tmp_path) as store:
        [row] = store.rows()
    assert row["status"] == "crashed" and "unknown solver 'mine'" in row["error"]


def test_a_worker_needs_only_the_planners_module_for_cluster_matrices(plain_workers, monkeypatch):
    monkeypatch.setitem(registry.PATH_PLANNERS, "mine", "my_planner:StraightOrExactPlanner")  # the coordinator's only
    pmap, instance = load_map(EXAMPLES / "map.json"), load_instance(EXAMPLES / "instance.json")
    local = build_cost_matrices(pmap, instance, "mine", robot_radius_m=0.5, workers=1, cache_dir=None)
    remote = build_cost_matrices(pmap, instance, "mine", robot_radius_m=0.5, cache_dir=None,
                                 scheduler=plain_workers.scheduler_address)
    for key in ("C_rt", "C_t", "C_tr"):
        assert np.array_equal(getattr(local, key), getattr(remote, key)), key
    problem = json.loads((EXAMPLES / "problem.json").read_text())
    assert np.allclose(remote.C_t, problem["costs"]["task_task"], rtol=1e-12)


def test_a_worker_solve_carries_the_workers_machine_into_its_row():
    from mrtpp.harness.executors import solve_on_worker
    from mrtpp.core.provenance import machine
    from mrtpp.core.solver import warm_up_problem
    from mrtpp.core.stopping import StoppingRule

    outcome = solve_on_worker(warm_up_problem(), "auction", {}, StoppingRule(30.0), 0, 5.0)
    assert outcome.status == "returned" and outcome.machine == machine()
