"""The depot-forest bound on the sum of the routes (``forest_m`` of mrtpp/core/bounds.py) against enumerated optima."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrtpp.methods.auction import AuctionSolver
from mrtpp.core.bounds import _route_room_m, _smallest_largest_route_m, forest_bound_m, lower_bounds
from mrtpp.sources.formats import literature_instances, literature_problem
from mrtpp.core.problem import Problem, evaluate
from small_instances import enumerated_optimum_m, non_metric_problem, route_m, small_problems

TOLERANCE = 1 + 1e-9


def unlimited(problem: Problem) -> np.ndarray:
    return np.full(problem.n_robots, math.inf)


def shared_depot_problem(seed: int, n_robots: int, n_tasks: int, detour: float, shortcut: float,
                         limits: bool) -> Problem:
    """Every robot at robot 0's depot of ``non_metric_problem`` (identical legs), per-robot ``max_tasks``
    adding up to at least ``T``; with ``limits``, each ``max_distance`` is 1-1.3x the robot's route in a
    random capacity-respecting solution (``inf`` for some), which therefore stays feasible."""
    base = non_metric_problem(seed, 1, n_tasks, detour, shortcut, False)
    rng = np.random.default_rng(seed + 1)
    capacity = rng.integers(1, n_tasks + 1, n_robots)
    while capacity.sum() < n_tasks:
        capacity[rng.integers(n_robots)] += 1
    C_rt, C_tr = np.repeat(base.C_rt, n_robots, axis=0), np.repeat(base.C_tr, n_robots, axis=1)
    shell = Problem.from_matrices("shell", np.repeat(base.robots, n_robots, axis=0), base.tasks, C_rt, base.C_t,
                                  C_tr, max_tasks=capacity.tolist(), max_distance=None)
    limit = [None] * n_robots
    if limits:
        slots = rng.permutation(np.repeat(np.arange(n_robots), capacity))[:n_tasks]
        order = rng.permutation(n_tasks)
        for i in range(n_robots):
            length = route_m(shell, i, [int(j) for j in order[slots == i]])
            if rng.random() < 0.7:
                limit[i] = length * rng.uniform(1.0, 1.3) if length > 0 else float(rng.uniform(1.0, 3000.0))
    return Problem.from_matrices(f"shared-{seed}", shell.robots, shell.tasks, C_rt, shell.C_t, C_tr,
                                 max_tasks=capacity.tolist(), max_distance=limit)


@st.composite
def shared_depot_problems(draw, max_tasks: int = 7, max_robots: int = 3):
    """``shared_depot_problem`` with T <= ``max_tasks``, R <= ``max_robots``: few robots, long tours."""
    return shared_depot_problem(draw(st.integers(0, 2**32 - 1)), draw(st.integers(1, max_robots)),
                                draw(st.integers(1, max_tasks)), draw(st.sampled_from([0.0, 0.2, 0.5])),
                                draw(st.sampled_from([0.0, 0.1, 0.3])), draw(st.booleans()))


def circle_problem(n_tasks: int, n_robots: int, radius_m: float = 1000.0) -> Problem:
    """``n_robots`` robots at the centre of ``n_tasks`` tasks evenly spread on a circle (Euclidean legs)."""
    angle = 2 * np.pi * np.arange(n_tasks) / n_tasks
    tasks = radius_m * np.c_[np.cos(angle), np.sin(angle)]
    C_t = np.hypot(*(tasks[:, None] - tasks[None]).transpose(2, 0, 1))
    C_rt = np.full((n_robots, n_tasks), radius_m)
    return Problem.from_matrices("circle", np.zeros((n_robots, 2)), tasks, C_rt, C_t, C_rt.T.copy(),
                                 max_tasks=n_tasks, max_distance=None)


@settings(max_examples=120, deadline=None)
@given(st.one_of(small_problems(), shared_depot_problems()), st.integers(1, 60))
def test_forest_bound_never_exceeds_the_enumerated_optimum(problem, steps):
    # any penalties give a bound: so does every prefix of the ascent
    optimum = enumerated_optimum_m(problem)
    assert math.isfinite(optimum)
    assert forest_bound_m(problem, problem.max_distance, steps) <= optimum * TOLERANCE
    bounds = lower_bounds(problem)
    assert bounds.distance_limited and bounds.best_m <= optimum * TOLERANCE


@settings(max_examples=60, deadline=None)
@given(st.one_of(small_problems(), shared_depot_problems()))
def test_forest_bound_without_limits_holds_for_every_complete_solution(problem):
    free = Problem.from_matrices("free", problem.robots, problem.tasks, problem.C_rt, problem.C_t, problem.C_tr,
                                 max_tasks=problem.max_tasks.tolist(), max_distance=None)
    assert forest_bound_m(problem, unlimited(problem)) <= enumerated_optimum_m(free) * TOLERANCE


def test_the_property_tests_reach_cases_where_the_forest_bound_decides():
    # the property tests above are not vacuous: on such draws the forest bound is the strongest bound
    deciding = [p for p in (shared_depot_problem(seed, 2, 7, 0.2, 0.1, seed % 2 == 0) for seed in range(12))
                if (b := lower_bounds(p)).forest_m > max(b.round_trip_m, b.matching_m)]
    assert len(deciding) >= 3
    assert all(lower_bounds(p).best_m <= enumerated_optimum_m(p) * TOLERANCE for p in deciding)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_smallest_largest_route_is_the_first_z_with_enough_room(seed, n_classes):
    rng = np.random.default_rng(seed)
    lam = rng.uniform(-2000.0, 500.0, n_classes)
    limit_m = np.where(rng.random(n_classes) < 0.5, math.inf, rng.uniform(10.0, 3000.0, n_classes))
    count = rng.integers(1, 4, n_classes)
    total_m = float(rng.uniform(1.0, 8000.0))
    z = _smallest_largest_route_m(total_m, lam, limit_m, count)
    grid = np.linspace(0.0, 20000.0, 4001)
    room = np.array([_route_room_m(v, lam, limit_m, count) for v in grid])
    if not math.isfinite(z):
        assert room.max() < total_m and _route_room_m(1e300, lam, limit_m, count) < total_m
        return
    assert _route_room_m(z, lam, limit_m, count) >= total_m * (1 - 1e-12)
    assert (room[grid < z * (1 - 1e-9)] < total_m).all()  # no smaller z has the room
    assert z == 0.0 or _route_room_m(z * (1 - 1e-9), lam, limit_m, count) < total_m


def test_forest_bound_is_strictly_stronger_than_the_round_trip_on_a_long_tour():
    # one robot at the centre of seven tasks on a circle: the farthest round trip is a diameter, the
    # tour goes once around
    problem = circle_problem(7, 1)
    optimum = enumerated_optimum_m(problem)
    bounds = lower_bounds(problem)
    assert bounds.round_trip_m == pytest.approx(2000.0)
    assert bounds.round_trip_m * 1.2 < bounds.forest_m <= optimum * TOLERANCE
    assert bounds.forest_m >= optimum * 0.99  # symmetric Euclidean legs: the ascent nearly closes the gap


def test_forest_bound_grows_with_the_tours_of_few_robots():
    # three robots at the centre of 60 tasks in a 5 km square: the mean route beats the farthest round trip
    rng = np.random.default_rng(3)
    points = np.vstack([[2500.0, 2500.0], rng.uniform(0.0, 5000.0, (60, 2))])
    legs = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
    legs[1:, 1:] *= rng.uniform(1.0, 1.3, (60, 60))  # asymmetric task legs
    C_rt, C_tr = np.repeat(legs[:1, 1:], 3, axis=0), np.repeat(legs[1:, :1], 3, axis=1)
    problem = Problem.from_matrices("few-robots", np.repeat(points[:1], 3, axis=0), points[1:], C_rt, legs[1:, 1:],
                                    C_tr, max_tasks=60, max_distance=None)
    bounds = lower_bounds(problem)
    heuristic = evaluate(problem, AuctionSolver().solve(problem))
    assert heuristic.feasible
    assert max(bounds.round_trip_m, bounds.matching_m) * 1.2 < bounds.forest_m == bounds.best_m
    assert bounds.forest_m <= heuristic.max_distance_m


def test_forest_bound_uses_max_distance():
    # two robots at the centre of six tasks on a circle; robot 1 may only travel one task's round trip,
    # so robot 0 must drive nearly the whole tour
    base = circle_problem(6, 2)
    limited = Problem.from_matrices("limited", base.robots, base.tasks, base.C_rt, base.C_t, base.C_tr,
                                    max_tasks=6, max_distance=[None, 2000.0 * 1.01])
    optimum = enumerated_optimum_m(limited)
    with_limits = forest_bound_m(limited, limited.max_distance)
    assert forest_bound_m(limited, unlimited(limited)) * 1.3 < with_limits <= optimum * TOLERANCE


def test_forest_bound_shows_infeasible_limits_the_matching_misses():
    # two robots at the centre of 24 tasks on a circle (radius r, neighbours s apart), 4200 m each: a
    # route through k tasks is at least 2 r + (k - 1) s (every two tasks are at least s apart), so the
    # robot with 12 or more tasks needs 4871 m and no solution exists; the matching's route estimate
    # (r + k s) lets each robot take 12, the sum of the routes does not
    base = circle_problem(24, 2)
    tight = Problem.from_matrices("tight", base.robots, base.tasks, base.C_rt, base.C_t, base.C_tr,
                                  max_tasks=24, max_distance=4200.0)
    assert 2000.0 + 11 * base.C_t[0, 1] > 4200.0 >= 1000.0 + 12 * base.C_t[0, 1]
    assert forest_bound_m(tight, tight.max_distance) == math.inf
    bounds = lower_bounds(tight)
    assert not bounds.distance_limited and math.isfinite(bounds.forest_m)
    free = evaluate(base, AuctionSolver().solve(base))
    assert free.feasible and bounds.best_m <= free.max_distance_m * TOLERANCE


def test_forest_bound_on_the_min_max_mtsp_literature():
    # below the best largest tour published for each instance; above the other bounds with three salesmen
    instances = literature_instances()
    assert len(instances) == 12
    for instance in instances:
        bounds = lower_bounds(literature_problem(instance.name))
        assert bounds.best_m <= instance.best_published + 0.05, instance.name  # published to 1-2 decimals
        if instance.salesmen == 3:
            assert bounds.forest_m > max(bounds.round_trip_m, bounds.matching_m), instance.name


def test_the_search_bound_is_the_round_trip_and_matching_bound_without_the_forest():
    from mrtpp.core.bounds import lower_bounds, search_bound_m
    from mrtpp.sources.formats import literature_problem

    for name in ("mtsp51-m3", "mtsp150-m3"):
        problem = literature_problem(name)
        bounds = lower_bounds(problem)
        assert search_bound_m(problem) == max(bounds.round_trip_m, bounds.matching_m) <= bounds.best_m
