"""The proposed auction (Section IV-B): released routes in reference mode, valid routes by default."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtpp.methods.auction import (AuctionSolver, _review, memory_aware_bid, reference_memory_aware_bid,
                           run_auction)
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem
from mrtpp.core.stopping import StoppingRule

from auction_cases import FIXTURES, assignment_violations, fixture, problems, random_problem


@pytest.mark.parametrize("name", FIXTURES)
def test_reference_mode_returns_the_released_routes(auction_fixture, name):
    problem, expected = fixture(auction_fixture, name)
    assert AuctionSolver(compat="reference").solve(problem).routes == expected["lmta"]["routes"]


@pytest.mark.parametrize("name", FIXTURES)
def test_default_mode_assigns_every_task_once_within_capacity(auction_fixture, name):
    problem, _ = fixture(auction_fixture, name)
    solution = AuctionSolver().solve(problem, stop=StoppingRule(10.0), seed=0)
    assert assignment_violations(problem, solution) == []
    assert solution.info["rounds"] == problem.n_tasks


@settings(max_examples=150, deadline=None)
@given(problems())
def test_default_mode_is_valid_on_random_problems(problem):
    solution = AuctionSolver().solve(problem)
    assert assignment_violations(problem, solution) == []
    if problem.max_tasks.sum() == problem.n_tasks:
        assert [len(route) for route in solution.routes] == problem.max_tasks.tolist()


def exhaustive_default(problem: Problem) -> list[list[int]]:
    """Default mode with every bid recomputed every round (no lazy re-scoring), for comparison.

    Shares only the bid rule and the review with the solver.
    """
    n_robots, n_tasks = problem.n_robots, problem.n_tasks
    routes = np.zeros((n_robots, n_tasks), dtype=np.int64)
    n_route = np.zeros(n_robots, dtype=np.int64)
    length = np.zeros(n_robots)
    free = list(range(n_tasks))
    args = (problem.C_rt, problem.C_t, problem.C_tr)
    while free:
        choice = np.full(n_robots, -1, dtype=np.int64)
        best = np.full(n_robots, -1.0)
        for robot in range(n_robots):
            if n_route[robot] < problem.max_tasks[robot]:
                for task in free:
                    bid = memory_aware_bid(robot, task, routes[robot], n_route[robot], length[robot], *args,
                                           problem.max_distance[robot], problem.discount, problem.distance_unit)
                    if bid > best[robot]:
                        best[robot], choice[robot] = bid, task
        top = int(np.argmax(best))
        task = int(choice[top])
        partner, crossing = _review(top, task, choice, best, routes, n_route, problem.robots, problem.tasks,
                                    problem.max_tasks, False, problem.distance_unit)
        winner = top
        if partner >= 0:
            tail = routes[partner, crossing:n_route[partner]].copy()
            routes[top, n_route[top]:n_route[top] + len(tail)] = tail
            n_route[top] += len(tail)
            n_route[partner] = crossing
            for robot in (top, partner):
                route = routes[robot, :n_route[robot]]
                length[robot] = 0.0
                if len(route):
                    length[robot] += problem.C_rt[robot, route[0]]
                    for here, there in zip(route[:-1], route[1:]):
                        length[robot] += problem.C_t[here, there]
            winner = partner
        n = n_route[winner]
        length[winner] += problem.C_rt[winner, task] if n == 0 else problem.C_t[routes[winner, n - 1], task]
        routes[winner, n] = task
        n_route[winner] += 1
        free.remove(task)
    return [routes[robot, :n_route[robot]].tolist() for robot in range(n_robots)]


@settings(max_examples=60, deadline=None)
@given(problems(euclidean=st.just(True)))
def test_lazy_rescoring_picks_the_same_bids_as_rescoring_everything(problem):
    # With the triangle inequality a stored score is an upper bound of the fresh one, so the lazy
    # queue must find exactly the best fresh bid every round.
    assert AuctionSolver().solve(problem).routes == exhaustive_default(problem)


def crossing_case():
    """Robot 0 (no tasks) bids for task 2; robot 1's route depot -> 0 -> 1 crosses that leg.

    Handing over gives robot 0 [1] and robot 1 [0, 2]: shorter in metres (55.9 + 11.2 -> 46.4 + 11.2),
    longer when, as released, depot legs are added in kilometres (11.18 -> 36.40 m of task legs).
    """
    robots, tasks, capacity = read_only(np.array([[0.0, 0.0], [20.0, 0.0]]),
                                        np.array([[10.0, 5.0], [0.0, 10.0], [20.0, 40.0]]),
                                        np.array([3, 3], dtype=np.int64))
    routes = np.array([[0, 0], [0, 1]], dtype=np.int64)
    n_route = np.array([0, 2], dtype=np.int64)
    return robots, tasks, routes, n_route, capacity


@pytest.mark.parametrize("reference, expected", [(False, (1, 1)), (True, (-1, -1))])
def test_review_compares_lengths_in_consistent_units_by_default(reference, expected):
    robots, tasks, routes, n_route, capacity = crossing_case()
    choice = np.array([2, 2], dtype=np.int64)
    bids = np.array([0.9, 0.89])
    assert _review(0, 2, choice, bids, routes, n_route, robots, tasks, capacity, reference, 1000.0) == expected


def test_review_needs_a_close_competitor_for_the_same_task_and_room_for_the_tail():
    robots, tasks, routes, n_route, capacity = crossing_case()
    far_bids = np.array([0.9, 0.87])
    assert _review(0, 2, np.array([2, 2]), far_bids, routes, n_route, robots, tasks, capacity, False, 1e3) == (-1, -1)
    other_task = np.array([2, 0])
    bids = np.array([0.9, 0.89])
    assert _review(0, 2, other_task, bids, routes, n_route, robots, tasks, capacity, False, 1e3) == (-1, -1)
    (full,) = read_only(np.array([0, 3], dtype=np.int64))
    assert _review(0, 2, np.array([2, 2]), bids, routes, n_route, robots, tasks, full, False, 1e3) == (-1, -1)


def read_only(*arrays):
    for array in arrays:
        array.flags.writeable = False
    return arrays


def one_robot_matrices(unit=1.0):
    """One robot, two tasks, lengths in metres divided by ``unit``, read-only as the kernels take them."""
    return read_only(np.array([[1000.0, 2000.0]]) / unit, np.array([[0.0, 500.0], [500.0, 0.0]]) / unit,
                     np.array([[1000.0], [3000.0]]) / unit)


def test_memory_aware_bid_is_algorithm_2():
    C_rt, C_t, C_tr = one_robot_matrices()
    route = np.array([0, 0], dtype=np.int64)
    # route [0] of length 1000 m, then task 1: l_temp = 1500 m, return 3000 m
    assert memory_aware_bid(0, 1, route, 1, 1000.0, C_rt, C_t, C_tr, 5000.0, 0.95, 1000.0) == 0.95 ** 1.5
    assert memory_aware_bid(0, 1, route, 1, 1000.0, C_rt, C_t, C_tr, 4000.0, 0.95, 1000.0) == 0.1 * 0.95 ** 1.5
    assert memory_aware_bid(0, 1, route, 0, 0.0, C_rt, C_t, C_tr, 4000.0, 0.95, 1000.0) == 0.1 * 0.95 ** 2.0


def test_reference_bid_only_applies_the_limit_below_1000_m():
    C_rt, C_t, C_tr = one_robot_matrices(unit=1000.0)
    route = np.array([0, 0], dtype=np.int64)
    assert reference_memory_aware_bid(0, 1, route, 1, 1.0, C_rt, C_t, C_tr, 4000.0, 0.95, 1000.0) == 0.95 ** 1.5
    assert reference_memory_aware_bid(0, 1, route, 1, 1.0, C_rt, C_t, C_tr, 999.0, 0.95, 1000.0) == 0.001


def test_unknown_compat_mode_is_bad_input():
    with pytest.raises(InputError, match="compat"):
        AuctionSolver(compat="released")
    with pytest.raises(InputError, match="compat"):
        run_auction(random_problem(0, 2, 3, 2, None), memory_aware_bid, reference_memory_aware_bid, "x")
