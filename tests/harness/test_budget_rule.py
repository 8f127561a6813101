"""The budget rule: an anytime solve that answers past its search budget (2%, at least 0.1 s) is a timeout
with its one-line reason, and a solver whose set-up outlasts the budget says so and keeps a complete plan."""

import numpy as np
import pytest

from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver
from mrtpp.baselines.tasks.ortools_routing import ORToolsMinMaxSolver
from mrtpp.harness.config import BenchConfig, Group, SolverEntry
from mrtpp.harness.isolation import SolveOutcome
from mrtpp.experiments.grid import Job, make_row
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.core.solver import over_budget
from mrtpp.core.stopping import StoppingRule


def _problem(seed=3, robots=3, tasks=12):
    rng = np.random.default_rng(seed)
    depots, points = rng.uniform(0, 1000, (robots, 2)), rng.uniform(0, 1000, (tasks, 2))
    between = lambda a, b: np.linalg.norm(a[:, None] - b[None], axis=2)  # noqa: E731
    return Problem.from_matrices("budget", depots, points, between(depots, points), between(points, points),
                                 between(points, depots), max_tasks=6, max_distance=1e9)


def _job(problem, budget_s):
    entry = SolverEntry("lkh3-minmax", "lkh3-minmax", {"budget_s": budget_s})
    return Job(group="", instance="T12R3", trial=0, seed=0, solver_seed=0, entry=entry,
               settings={"budget_s": budget_s}, config_hash="x", problem=problem, matrix_time_s=0.0,
               lower_bound_m=0.0, problem_hash="h", instance_label="l")


def test_the_rule_allows_two_percent_and_at_least_a_tenth_of_a_second():
    assert not over_budget(30.6, 30.0) and over_budget(30.61, 30.0)
    assert not over_budget(1.1, 1.0) and over_budget(1.11, 1.0)
    assert not over_budget(1e6, None)


def test_an_answer_past_the_budget_is_a_timeout_with_its_reason():
    problem = _problem()
    routes = [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]]
    config = BenchConfig(name="rule", groups=(Group.of("", instances=["T12R3"]),), solvers=(), time_limit_s=600.0)
    late = SolveOutcome("returned", routes=routes, solve_time_s=31.0,
                        ended=Outcome(StopReason.BUDGET, budget_note="building the model took 41.0 s"))
    row = make_row(_job(problem, 30.0), late, config)
    assert row["status"] == "timeout" and row["routes"] == routes
    assert row["error"] == ("answered after 31 s, over its 30 s search budget (building the model took 41.0 s)")
    in_time = SolveOutcome("returned", routes=routes, info={}, solve_time_s=30.5)
    assert make_row(_job(problem, 30.0), in_time, config)["status"] == "ok"
    no_budget = make_row(_job(problem, None), late, config)
    assert no_budget["status"] == "ok"


@pytest.mark.parametrize("solver", [LKH3MinMaxSolver, ORToolsMinMaxSolver])
def test_a_set_up_past_the_budget_returns_a_complete_start_and_says_so(solver):
    problem = _problem()
    instance = solver()
    instance.warm_up()
    solution = instance.solve(problem, stop=StoppingRule(60.0, 1e-6), seed=0)
    assert "of the search time" in solution.outcome.budget_note
    assert solution.outcome.stopped_by is StopReason.BUDGET and solution.outcome.converged
    evaluation = evaluate(problem, Solution(solution.routes))
    assert evaluation.complete and evaluation.feasible
