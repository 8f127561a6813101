"""The plug-in examples of docs/own-solver.md and docs/own-planner.md: ``examples/my_solver.py`` run through
``mrtpp bench`` and ``mrtpp plan`` with ``MRTPP_SOLVERS``, ``examples/my_planner.py`` through ``mrtpp paths`` and
``mrtpp matrix`` with ``MRTPP_PLANNERS``, and each file's own promises."""

import csv
import json
import math
import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from mrtpp.maps import load_map
from mrtpp.planning.base import declared as planner_declared
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, evaluate, load_problem
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule
from repo_paths import REPO

EXAMPLES = REPO / "examples"
SOLVER = "mine=my_solver:InsertionSolver"
PLANNER = "mine=my_planner:StraightOrExactPlanner"


@pytest.fixture
def examples_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))


def mrtpp(*arguments, cwd, **variables) -> subprocess.CompletedProcess:
    """``mrtpp ARGUMENTS`` in ``cwd`` with the examples importable and ``variables`` set in its environment."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(EXAMPLES), os.environ.get("PYTHONPATH")])),
           **variables}
    return subprocess.run([sys.executable, "-m", "mrtpp", *map(str, arguments)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def random_problem(seed: int, robots: int, tasks: int, max_tasks, max_distance) -> Problem:
    """Euclidean points in a 1 km square, depots on its left edge."""
    rng = np.random.default_rng(seed)
    depots = np.column_stack([np.zeros(robots), rng.uniform(0, 1000, robots)])
    points = rng.uniform(0, 1000, (tasks, 2))
    C_rt = np.hypot(*(depots[:, None] - points[None]).transpose(2, 0, 1))
    C_t = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    return Problem.from_matrices(f"random-{seed}", depots, points, C_rt, C_t, C_rt.T.copy(), max_tasks=max_tasks,
                                 max_distance=max_distance)


def test_my_solver_runs_in_mrtpp_bench(tmp_path):
    run = mrtpp("bench", "T10R2", "--trials", "1", "--solvers", "mine,auction", "--results", tmp_path / "results",
                cwd=tmp_path, MRTPP_SOLVERS=SOLVER)
    assert run.returncode == 0, run.stderr
    with sqlite3.connect(tmp_path / "results" / "runs.sqlite") as db:
        rows = {solver: (status, json.loads(routes), json.loads(info)) for solver, status, routes, info in
                db.execute("SELECT solver, status, routes, info FROM runs")}
    status, routes, info = rows["mine"]
    assert status == "ok" and sorted(task for route in routes for task in route) == list(range(10))
    assert info["stopped_by"] == "converged" and info["budget_s"] == 10.0  # the grid's budget, through the rule
    assert rows["auction"][0] == "ok"
    table = {row["solver"]: row for row in csv.DictReader((tmp_path / "results" / "bench-T10R2.csv").open())}
    assert table["mine"]["trials"] == "1" and table["mine"]["infeasible"] == "0"


def test_my_solver_through_mrtpp_plan(tmp_path):
    run = mrtpp("plan", "--problem", EXAMPLES / "problem.json", "--solver", "mine", "--budget", "0.5",
                "--out", tmp_path / "solution.json", cwd=tmp_path, MRTPP_SOLVERS=SOLVER)
    assert run.returncode == 0, run.stderr
    document = json.loads((tmp_path / "solution.json").read_text())
    assert document["feasible"] and document["info"]["budget_s"] == 0.5
    assert document["max_distance"] == pytest.approx(document["lower_bound_m"])  # this small draw: at its bound


def test_my_solver_declares_what_the_harness_reads(examples_path):
    from my_solver import InsertionSolver

    assert declared(InsertionSolver, "anytime") is True and declared(InsertionSolver, "compat_modes") == ()
    solver = InsertionSolver(improve=False)
    assert solver.params == {"improve": False} and InsertionSolver.default_budget_s == 1.0
    declared(solver, "warm_up")()
    with pytest.raises(Exception, match="unknown setting 'iterations'"):
        InsertionSolver(iterations=3)


def test_my_solver_keeps_every_limit_or_reports_the_overrun(examples_path):
    from my_solver import InsertionSolver

    overruns = 0
    for seed in range(12):
        robots, tasks = 2 + seed % 4, 9 + 3 * seed
        capacity = -(-tasks // robots) + seed % 2
        limit = 2300.0 if seed % 3 else np.inf
        problem = random_problem(seed, robots, tasks, capacity, limit)
        solution = InsertionSolver().solve(problem, stop=StoppingRule(30.0), seed=0)
        evaluation = evaluate(problem, solution)
        assert evaluation.complete, seed
        assert all(len(route) <= capacity for route in solution.routes), seed
        over = [v for v in evaluation.violations if "over max_distance" in v]
        assert len(over) == len(evaluation.violations), evaluation.violations  # only distance overruns
        assert not over or solution.info["inserted_over_limit"] > 0, seed  # moves never break a limit
        overruns += bool(over)
    assert 0 < overruns < 12  # the limits bind on some of these problems, not on all


def test_my_solver_improves_the_insertion_and_stops_at_its_budget(examples_path):
    from my_solver import InsertionSolver

    problem = load_problem(REPO / "tests" / "data" / "auction" / "T200R20-s1-exact.json")
    inserted = InsertionSolver(improve=False).solve(problem, stop=StoppingRule(60.0), seed=0)
    improved = InsertionSolver().solve(problem, stop=StoppingRule(60.0), seed=0)
    assert improved.outcome == Outcome(StopReason.CONVERGED) and improved.info["moves"] > 0
    assert evaluate(problem, improved).max_distance_m < evaluate(problem, inserted).max_distance_m
    cut = InsertionSolver().solve(problem, stop=StoppingRule(60.0, 1e-9), seed=0)
    assert (cut.outcome.stopped_by, cut.info["moves"]) == (StopReason.BUDGET, 0) and cut.routes == inserted.routes
    unbounded = InsertionSolver().solve(problem, stop=StoppingRule(60.0, math.inf), seed=0)
    assert unbounded.routes == improved.routes and inserted.outcome == Outcome()  # no search to stop


def test_my_solver_says_it_did_not_converge_when_the_limit_ends_the_insertion(examples_path):
    from my_solver import InsertionSolver

    problem = load_problem(EXAMPLES / "problem.json")
    ticking = iter(range(0, 10**6, 100))  # a clock 100 s further on at every reading: past the limit at once
    solution = InsertionSolver().solve(problem, stop=StoppingRule(60.0, clock=lambda: next(ticking)), seed=0)
    assert solution.outcome == Outcome(StopReason.TIME_LIMIT, converged=False)
    assert solution.info["placed"] < problem.n_tasks


def test_my_planner_runs_in_mrtpp_paths(tmp_path):
    out = tmp_path / "paths.csv"
    run = mrtpp("paths", "--map", EXAMPLES / "map.json", "--cases", EXAMPLES / "path-cases.json",
                "--planners", "mine,exact", "--out", out, cwd=tmp_path, MRTPP_PLANNERS=PLANNER)
    assert run.returncode == 0, run.stderr
    rows = list(csv.DictReader(out.open()))
    mine = {row["case"]: row for row in rows if row["planner"] == "mine"}
    exact = {row["case"]: row for row in rows if row["planner"] == "exact"}
    assert len(mine) == len(exact) == 5
    for case, row in mine.items():
        assert (row["status"], row["collision_free"]) == ("ok", "True")
        assert row["length_m"] == exact[case]["length_m"]  # the exact planner's lengths, to the millimetre
    assert {row["waypoints"] for row in mine.values()} > {"2"}  # straight segments and detours both


def test_my_planner_builds_the_exact_matrices_with_mrtpp_matrix(tmp_path):
    run = mrtpp("matrix", "--map", EXAMPLES / "map.json", "--instance", EXAMPLES / "instance.json",
                "--planner", "mine", "--robot-radius", "0.5", "--max-tasks", "4", "--max-distance", "300",
                "--out", tmp_path / "mine.json", cwd=tmp_path, MRTPP_PLANNERS=PLANNER)
    assert run.returncode == 0, run.stderr
    mine = load_problem(tmp_path / "mine.json")
    problem = load_problem(EXAMPLES / "problem.json")  # its matrices come from the exact planner
    assert list(mine.max_tasks) == list(problem.max_tasks) and list(mine.max_distance) == list(problem.max_distance)
    for key in ("C_rt", "C_t", "C_tr"):
        assert np.allclose(getattr(mine, key), getattr(problem, key), rtol=1e-12, atol=1e-9), key


def test_my_planner_follows_the_planner_contract(examples_path):
    from my_planner import StraightOrExactPlanner

    pmap = load_map(EXAMPLES / "map.json")
    planner = StraightOrExactPlanner(pmap, robot_radius_m=0.5)
    assert planner.params == {"robot_radius_m": 0.5}
    assert planner_declared(planner, "time_limited") is False and planner_declared(planner, "length_matrix") is None
    assert planner_declared(planner, "plan_lengths") is not None
    inside, free, behind = (24.0, 20.0), (10.0, 30.0), (40.0, 30.0)  # a point in obstacle 0, and two either side
    assert planner.plan(inside, free) is None
    path = planner.plan(free, behind)
    assert len(path.points) > 2 and path.length_m == pytest.approx(planner.exact.plan(free, behind).length_m)
    lengths = planner.plan_lengths(np.array([inside, free, free]), np.array([free, behind, (15.0, 30.0)]))
    assert np.isnan(lengths[0]) and lengths[1] == pytest.approx(path.length_m) and lengths[2] == pytest.approx(5.0)
