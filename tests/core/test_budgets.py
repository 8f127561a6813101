"""Anytime solvers spend their search budget as wall time from the start of ``solve`` and then return.

The budget is the behaviour under test, so these tests measure it, with generous slack for a loaded
machine (1 s must come back within [0.9, 1.2] s). One-time costs (elkai's interpreter, compiled kernels)
are paid in ``warm_up`` before the clock starts, as the benchmark's child process does.
"""

import time

import pytest

from mrtpp.core import registry
from mrtpp.core.problem import evaluate, load_problem
from mrtpp.core.solver import declared

ANYTIME = sorted(name for name in registry.TASK_SOLVERS if name.endswith("-minmax"))
"""The min-max profiles of the baselines (registered as ``<baseline>-minmax``), whose budget is tested here."""


def timed_solve(name: str, problem, budget_s: float, seed: int = 0):
    solver = registry.task_solver(name)(budget_s=budget_s)
    solver.warm_up()
    begin = time.perf_counter()
    solution = solver.solve(problem, time_limit=60.0, seed=seed)
    return solution, time.perf_counter() - begin


def test_the_min_max_profiles_are_anytime_searches():
    assert ANYTIME == ["lkh3-minmax", "ortools-minmax", "pyvrp-minmax"]
    assert all(declared(registry.task_solver(name), "anytime") for name in ANYTIME)


@pytest.mark.parametrize("name", ANYTIME)
@pytest.mark.parametrize("fixture", ["T200R20-s1-exact", "T500R50-s1-exact"])
def test_a_one_second_budget_returns_after_about_one_second(name, fixture, test_data):
    if name == "pyvrp-minmax":
        pytest.importorskip("pyvrp")  # an optional extra
    problem = load_problem(test_data / f"auction/{fixture}.json")
    for seed in (0, 1):
        solution, took_s = timed_solve(name, problem, 1.0, seed)
        proven = solution.info.get("stopped_by") == "lower bound reached"  # nothing left to search for
        assert took_s <= 1.2 and (proven or took_s >= 0.9), f"{name} on {fixture} returned after {took_s:.3f} s"
        assert evaluate(problem, solution).feasible


def test_lkh3_minmax_keeps_its_greedy_start_when_no_run_finishes(test_data):
    from mrtpp.baselines.tasks import lkh3
    problem = load_problem(test_data / "auction/T500R50-s1-exact.json")
    solution, took_s = timed_solve("lkh3-minmax", problem, 0.3)
    graph = lkh3.adcvrp_graph(problem, problem.max_distance)
    greedy = lkh3.routes_from_tour(list(lkh3.greedy_tour(problem, graph.vehicles)), problem.n_robots,
                                   problem.n_tasks, graph.vehicles)
    assert took_s <= 0.45
    assert evaluate(problem, solution).feasible
    assert evaluate(problem, solution).max_distance_m <= evaluate(problem, type(solution)(greedy.routes)).max_distance_m


def test_lkh3_minmax_runs_every_call_in_the_child_started_by_warm_up(test_data):
    from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver

    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solver = LKH3MinMaxSolver(budget_s=3.0)
    solver.warm_up()
    child = solver._session._child.pid
    first = solver.solve(problem, time_limit=60.0, seed=0)
    second = solver.solve(problem, time_limit=60.0, seed=1)
    assert first.info["lkh_calls"] + second.info["lkh_calls"] >= 1
    assert solver._session._child.pid == child  # runs, and a run killed at the deadline, kept the child


def test_ortools_minmax_counts_model_building_in_its_budget(test_data):
    problem = load_problem(test_data / "auction/T500R50-s1-exact.json")
    solution, took_s = timed_solve("ortools-minmax", problem, 2.0)
    assert 1.8 <= took_s <= 2.4
    assert solution.info["search_limit_s"] < 2.0


def test_lkh3_minmax_can_start_from_the_balanced_insertion(test_data):
    from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion
    from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver
    from mrtpp.core.problem import Solution

    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solver = LKH3MinMaxSolver(budget_s=1.0, balanced_start=True)
    solver.warm_up()
    solution = solver.solve(problem, time_limit=60.0, seed=0)
    start = evaluate(problem, Solution(balanced_insertion(problem)))
    assert evaluate(problem, solution).feasible
    assert evaluate(problem, solution).max_distance_m <= start.max_distance_m
