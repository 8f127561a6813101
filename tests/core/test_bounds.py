"""Lower bounds over the shortest-path closure (mrtpp/core/bounds.py): valid on non-metric matrices."""

import math

import numpy as np
import pytest
from hypothesis import given, settings

from mrtpp.core import registry
from mrtpp.core.bounds import closure, lower_bound_m, lower_bounds
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.core.problem import Problem, Solution, evaluate
from mrtpp.sources.scenario import draw_instance
from mrtpp.core.solver import declared
from mrtpp.core.stopping import StoppingRule
from small_instances import enumerated_optimum_m, non_metric_problem, small_problems


def direct_legs_bound_m(problem: Problem) -> float:
    """The textbook bound ``max_j min_i (C_rt[i, j] + C_tr[j, i])``: valid only on metric matrices."""
    return float((problem.C_rt + problem.C_tr.T).min(axis=0).max())


@pytest.mark.parametrize("seed", range(4))
def test_closure_legs_match_floyd_warshall(seed):
    rng = np.random.default_rng(seed)
    R, T = 3, 9
    C_t = rng.uniform(0.0, 100.0, (T, T)) * (rng.random((T, T)) < 0.6)  # zeros: ties and free arcs
    C_t[rng.random((T, T)) < 0.2] = 1e5  # long arcs: some walks must go around
    C_rt, C_tr = rng.uniform(0.0, 100.0, (R, T)), rng.uniform(0.0, 100.0, (T, R))
    D = C_t.copy()
    np.fill_diagonal(D, 0.0)
    for k in range(T):
        D = np.minimum(D, D[:, [k]] + D[[k], :])
    problem = Problem.from_matrices("random", [[0, 0]] * R, [[1, 0]] * T, C_rt, C_t, C_tr, max_tasks=T,
                                    max_distance=None)
    legs = closure(problem)
    out = (C_rt[:, :, None] + D[None, :, :]).min(axis=1)
    back = (D[:, :, None] + C_tr[None, :, :]).min(axis=1)
    off = D + np.diag(np.full(T, np.inf))
    assert np.allclose(legs.out, out) and np.allclose(legs.back, back)
    assert np.allclose(legs.round_trip, out + back.T)
    assert np.allclose(legs.next_task, off.min(axis=1)) and np.allclose(legs.prev_task, off.min(axis=0))


def test_round_trip_goes_through_other_tasks():
    # depot -> a -> b -> depot costs 3, the direct legs to either task 11: the old bound says 11
    problem = Problem.from_matrices("shortcut", [[0, 0]], [[1, 0], [2, 0]], [[1.0, 10.0]],
                                    [[0.0, 1.0], [10.0, 0.0]], [[10.0], [1.0]], max_tasks=2, max_distance=None)
    assert enumerated_optimum_m(problem) == 3.0
    assert direct_legs_bound_m(problem) == 11.0  # the old bound exceeds the optimum
    legs = closure(problem)
    assert legs.round_trip.tolist() == [[3.0, 3.0]]
    assert lower_bound_m(problem) == 3.0


def two_robot_problem(max_tasks, max_distance):
    """Both tasks are 1 m from robot 0's depot and 5 m from robot 1's (round trips 2 and 10)."""
    return Problem.from_matrices("two", [[0, 0], [9, 0]], [[1, 0], [0, 1]], [[1.0, 1.0], [5.0, 5.0]],
                                 [[0.0, 3.0], [3.0, 0.0]], [[1.0, 5.0], [1.0, 5.0]], max_tasks=max_tasks,
                                 max_distance=max_distance)


def test_matching_respects_max_tasks_and_max_distance():
    # robot 0 doing both leaves its depot once and each task once, every cheapest arc 1 m: at least 3 m
    free = lower_bounds(two_robot_problem(2, None))
    assert (free.round_trip_m, free.matching_m) == (2.0, 3.0)
    one_each = lower_bounds(two_robot_problem(1, None))
    assert one_each.matching_m == 10.0  # robot 1 must take one task
    limited = lower_bounds(two_robot_problem(2, [2.5, None]))
    assert limited.matching_m == 10.0 and limited.distance_limited  # robot 0 cannot do both within 2.5 m
    impossible = lower_bounds(two_robot_problem(2, [1.5, 1.5]))  # no robot can reach a task
    assert not impossible.distance_limited and impossible.matching_m == 3.0


@settings(max_examples=80, deadline=None)
@given(small_problems())
def test_bounds_never_exceed_the_enumerated_optimum(problem):
    optimum = enumerated_optimum_m(problem)
    bounds = lower_bounds(problem)
    assert math.isfinite(optimum) and bounds.distance_limited
    assert bounds.round_trip_m <= bounds.matching_m <= bounds.best_m == max(bounds.matching_m, bounds.forest_m)
    assert bounds.best_m <= optimum * (1 + 1e-9)


def test_the_old_bound_exceeds_the_optimum_on_random_non_metric_problems():
    # shortcut legs make routes through a neighbour shorter than a task's direct legs
    over = [p for p in (non_metric_problem(seed, 2, 5, 0.0, 0.3, False) for seed in range(40))
            if direct_legs_bound_m(p) > enumerated_optimum_m(p) * (1 + 1e-9)]
    assert over and all(lower_bound_m(p) <= enumerated_optimum_m(p) * (1 + 1e-9) for p in over)


@pytest.fixture(scope="module")
def ovs_problem():
    """T30R5 on the built-in large map with OVS matrices (non-metric), built without the cache."""
    pmap = load_map("large")
    instance = draw_instance(pmap, "T30R5", 7)
    m = build_cost_matrices(pmap, instance, "ovs", workers=1, cache_dir=None)
    return Problem.from_matrices("T30R5-s7", instance.robots, instance.tasks, m.C_rt, m.C_t, m.C_tr,
                                 max_tasks=15, max_distance=15000.0)


FASTER = {"lkh3": {"greedy_start": True}}
"""Settings that keep a solver's run short here; an anytime search gets a 2 s budget, as a grid gives one."""


@pytest.mark.parametrize("name", sorted(registry.TASK_SOLVERS))
def test_bound_is_below_every_solver_on_ovs_matrices(ovs_problem, name):
    solver = registry.task_solver(name)(**FASTER.get(name, {}))
    declared(solver, "warm_up")()  # as the runner does: compiling kernels must not eat the time limit
    stop = StoppingRule(20.0, 2.0 if declared(solver, "anytime") else None)
    evaluation = evaluate(ovs_problem, Solution(solver.solve(ovs_problem, stop=stop, seed=0).routes))
    bounds = lower_bounds(ovs_problem)
    assert evaluation.complete
    assert bounds.round_trip_m <= evaluation.max_distance_m
    if evaluation.feasible:
        assert bounds.best_m <= evaluation.max_distance_m
