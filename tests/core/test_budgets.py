"""Anytime solvers stop at the search budget their stopping rule gives, or at their own default.

What is tested is what each solver reports: which deadline stopped it (the outcome's ``stopped_by``), the
note it gives when its set-up outlasted the budget, and the figures the budget in force sets (LKH-3's run
limit, OR-Tools' search limit). No test here asserts a wall-clock bound, which a loaded machine breaks;
the rule's arithmetic is tested on an injected clock in ``test_outcome.py``. One-time costs (elkai's
interpreter, compiled kernels) are paid in ``warm_up`` before the clock starts, as the benchmark's child
process does.
"""

import pytest

from mrtpp.core import registry
from mrtpp.core.outcome import StopReason
from mrtpp.core.problem import Solution, evaluate, load_problem
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule

ANYTIME = sorted(name for name in registry.TASK_SOLVERS if name.endswith("-minmax"))
"""The min-max profiles of the baselines (registered as ``<baseline>-minmax``), whose budget is tested here."""


def warm_solver(name: str):
    if name == "pyvrp-minmax":
        pytest.importorskip("pyvrp")  # an optional extra
    solver = registry.task_solver(name)()
    solver.warm_up()
    return solver


def test_the_min_max_profiles_are_anytime_searches_with_a_budget_of_their_own():
    assert ANYTIME == ["lkh3-minmax", "ortools-minmax", "pyvrp-minmax"]
    for name in ANYTIME:
        cls = registry.task_solver(name)
        assert declared(cls, "anytime") and cls.default_budget_s == 10.0, name


@pytest.mark.parametrize("name", ANYTIME)
def test_a_budget_shorter_than_the_set_up_stops_the_search_by_the_budget(name, test_data):
    problem = load_problem(test_data / "auction/T200R20-s1-exact.json")
    solution = warm_solver(name).solve(problem, stop=StoppingRule(60.0, 1e-6), seed=0)
    assert solution.outcome.stopped_by is StopReason.BUDGET and solution.outcome.converged


@pytest.mark.parametrize("name", ANYTIME)
def test_a_one_second_budget_ends_the_search_before_the_limit_does(name, test_data):
    problem = load_problem(test_data / "auction/T200R20-s1-exact.json")
    solution = warm_solver(name).solve(problem, stop=StoppingRule(60.0, 1.0), seed=0)
    # the budget (or the bound, or PyVRP's last solve of its share of the budget), never the time limit
    assert solution.outcome.stopped_by in (StopReason.BUDGET, StopReason.LOWER_BOUND, StopReason.ITERATIONS)
    assert evaluate(problem, solution).feasible


def test_lkh3_minmax_shares_the_budget_in_force_among_its_runs(test_data):
    problem = load_problem(test_data / "auction/T500R50-s1-exact.json")  # its start is at the lower bound
    solver = warm_solver("lkh3-minmax")
    own = solver.solve(problem, stop=StoppingRule(60.0), seed=0)
    given = solver.solve(problem, stop=StoppingRule(60.0, 2.0), seed=0)
    assert own.info["run_limit_s"] == pytest.approx(0.05 * 10.0)  # run_share of its own 10 s budget
    assert given.info["run_limit_s"] == pytest.approx(0.25)  # min_run_s: 5% of 2 s is less
    assert own.outcome.stopped_by is given.outcome.stopped_by is StopReason.LOWER_BOUND


def test_lkh3_minmax_keeps_its_greedy_start_when_no_run_finishes(test_data):
    from mrtpp.baselines.tasks import lkh3
    problem = load_problem(test_data / "auction/T500R50-s1-exact.json")
    solution = warm_solver("lkh3-minmax").solve(problem, stop=StoppingRule(60.0, 0.3), seed=0)
    graph = lkh3.adcvrp_graph(problem, problem.max_distance)
    greedy = lkh3.routes_from_tour(list(lkh3.greedy_tour(problem, graph.vehicles)), problem.n_robots,
                                   problem.n_tasks, graph.vehicles)
    assert solution.outcome.stopped_by in (StopReason.BUDGET, StopReason.LOWER_BOUND)
    assert evaluate(problem, solution).feasible
    assert evaluate(problem, solution).max_distance_m <= evaluate(problem, Solution(greedy.routes)).max_distance_m


def test_lkh3_minmax_runs_every_call_in_the_child_started_by_warm_up(test_data):
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solver = warm_solver("lkh3-minmax")
    child = solver._session._child.pid
    first = solver.solve(problem, stop=StoppingRule(60.0, 3.0), seed=0)
    second = solver.solve(problem, stop=StoppingRule(60.0, 3.0), seed=1)
    assert first.info["lkh_calls"] + second.info["lkh_calls"] >= 1
    assert solver._session._child.pid == child  # runs, and a run killed at the deadline, kept the child


def test_ortools_minmax_counts_model_building_in_its_budget(test_data):
    problem = load_problem(test_data / "auction/T500R50-s1-exact.json")
    solution = warm_solver("ortools-minmax").solve(problem, stop=StoppingRule(60.0, 2.0), seed=0)
    assert solution.outcome.stopped_by is StopReason.BUDGET
    assert solution.info["search_limit_s"] < 2.0  # the search got what building the model left of the budget


def test_lkh3_minmax_can_start_from_the_balanced_insertion(test_data):
    from mrtpp.baselines.tasks.balanced_insertion import balanced_insertion
    from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver

    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solver = LKH3MinMaxSolver(balanced_start=True)
    solver.warm_up()
    solution = solver.solve(problem, stop=StoppingRule(60.0, 1.0), seed=0)
    start = evaluate(problem, Solution(balanced_insertion(problem)))
    assert evaluate(problem, solution).feasible
    assert evaluate(problem, solution).max_distance_m <= start.max_distance_m
