"""The lower bounds are computed once per problem (the harness's, before any clock) and the same on any
number of threads."""

import numpy as np

import mrtpp.core.bounds as bounds
from mrtpp.core.problem import Problem


def _problem(seed=5, robots=4, tasks=30):
    rng = np.random.default_rng(seed)
    depots, points = rng.uniform(0, 1000, (robots, 2)), rng.uniform(0, 1000, (tasks, 2))
    between = lambda a, b: np.linalg.norm(a[:, None] - b[None], axis=2)  # noqa: E731
    noise = rng.uniform(1.0, 1.3, (tasks, tasks))  # asymmetric, not metric
    return Problem.from_matrices("cache", depots, points, between(depots, points), between(points, points) * noise,
                                 between(points, depots), max_tasks=10, max_distance=1e6)


def test_threads_give_the_same_closure_to_the_bit():
    problem = _problem()
    one, two = bounds.closure(problem, threads=1), bounds.closure(problem, threads=3)
    assert np.array_equal(one.out, two.out) and np.array_equal(one.back, two.back)


def test_bounds_are_computed_once_and_the_search_bound_reads_them(monkeypatch):
    problem = _problem()
    fresh = _problem()  # the same matrices, another object: not known yet
    expected = bounds.search_bound_m(fresh)
    first = bounds.lower_bounds(problem, threads=2)
    calls = []
    monkeypatch.setattr(bounds, "closure", lambda *args, **kwargs: calls.append(args))
    assert bounds.lower_bounds(problem) is first
    assert bounds.search_bound_m(problem) == expected == max(first.round_trip_m, first.matching_m)
    assert bounds.lower_bound_m(problem) == first.best_m
    assert calls == []
