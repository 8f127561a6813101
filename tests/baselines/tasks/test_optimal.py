"""The exact min-max MILP (mrtpp/baselines/tasks/optimal.py) against enumeration, and its anytime behaviour."""

import importlib.util

import numpy as np
import pytest
from hypothesis import given, settings

from mrtpp.baselines.tasks.optimal import OptimalSolver
from mrtpp.core import registry
from mrtpp.methods.auction import AuctionSolver
from mrtpp.core.bounds import lower_bound_m
from mrtpp.core.outcome import StopReason
from mrtpp.core.problem import Problem, evaluate
from mrtpp.core.stopping import StoppingRule
from small_instances import enumerated_optimum_m, non_metric_problem, small_problems


def check_proven(problem: Problem, backend: str) -> dict:
    solution = OptimalSolver(backend=backend).solve(problem, stop=StoppingRule(60.0), seed=0)
    evaluation = evaluate(problem, solution)
    optimum = enumerated_optimum_m(problem)
    assert solution.info["status"] == "optimal" and solution.outcome.stopped_by is StopReason.LOWER_BOUND
    assert evaluation.feasible
    assert evaluation.max_distance_m == pytest.approx(optimum, rel=1e-6)
    assert lower_bound_m(problem) <= evaluation.max_distance_m * (1 + 1e-9)
    assert solution.info["dual_bound_m"] <= optimum * (1 + 1e-6)
    return solution.info


@settings(max_examples=40, deadline=None)
@given(small_problems())
def test_highs_proves_the_enumerated_optimum(problem):
    assert check_proven(problem, "highs")["backend"].startswith("highspy")


@settings(max_examples=15, deadline=None)
@given(small_problems())
def test_auto_backend_proves_the_enumerated_optimum(problem):
    backend = check_proven(problem, "auto")["backend"]
    assert backend.startswith("gurobipy" if importlib.util.find_spec("gurobipy") else "highspy")


def test_budget_stops_with_the_best_routes_and_a_dual_bound():
    problem = non_metric_problem(11, 3, 40, 0.2, 0.1, False)
    solution = OptimalSolver(backend="highs").solve(problem, stop=StoppingRule(30.0, 1.0), seed=0)
    evaluation = evaluate(problem, solution)
    heuristic = evaluate(problem, AuctionSolver().solve(problem))
    assert solution.info["status"] == "time limit" and solution.info["warm_start"] == "auction"
    assert evaluation.feasible and evaluation.max_distance_m <= heuristic.max_distance_m
    assert lower_bound_m(problem) <= solution.info["dual_bound_m"] <= evaluation.max_distance_m
    assert solution.outcome.stopped_by is StopReason.BUDGET  # the budget, not the 30 s limit, stopped it


def test_infeasible_limits_are_reported_with_the_heuristic_routes():
    rng = np.random.default_rng(0)
    legs = rng.uniform(100.0, 200.0, (5, 5))
    problem = Problem.from_matrices("tight", [[0, 0], [1, 0]], [[0, 1], [1, 1], [2, 1]], legs[:2, 2:], legs[2:, 2:],
                                    legs[2:, :2], max_tasks=2, max_distance=250.0)  # every round trip is >= 200 m
    solution = OptimalSolver(backend="highs").solve(problem, stop=StoppingRule(10.0), seed=0)
    assert solution.info["status"] == "infeasible"
    assert solution.routes == AuctionSolver().solve(problem).routes


def test_models_above_max_columns_are_not_built():
    problem = non_metric_problem(5, 2, 8, 0.2, 0.1, False)
    solution = OptimalSolver(backend="highs", max_columns=100).solve(problem, stop=StoppingRule(10.0), seed=0)
    assert solution.info["status"] == "too large"
    assert solution.routes == AuctionSolver().solve(problem).routes
    assert solution.info["dual_bound_m"] == lower_bound_m(problem)


def test_registered_as_an_anytime_solver():
    assert registry.task_solver("optimal") is OptimalSolver and OptimalSolver.anytime
    with pytest.raises(ValueError, match="backend"):
        OptimalSolver(backend="cplex")
