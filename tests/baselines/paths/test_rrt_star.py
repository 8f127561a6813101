"""RRT* (Fig. 3 baseline): collision-free first solutions, seeded determinism, the time limit."""

from __future__ import annotations

import numpy as np
import pytest

from mrtpp.baselines.paths import rrt_star
from mrtpp.baselines.paths.rrt_star import RRTStarPlanner
from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner
from mrtpp.maps import load_map
from mrtpp.planning.check import ShapelyCollisionCheck

from map_queries import free_pairs


@pytest.fixture(scope="module")
def small():
    pmap = load_map("small")
    return pmap, RRTStarPlanner(pmap, robot_radius_m=0.25, step_m=1.0, seed=0), \
        VisibilityGraphPlanner(pmap, robot_radius_m=0.25)


def _check(pmap, planner, exact, radius_m: float, n: int, seed: int) -> None:
    checker = ShapelyCollisionCheck(pmap, radius_m)
    starts, goals = free_pairs(exact.model, pmap, n, seed)
    solved = 0
    for start, goal in zip(starts, goals):
        best = exact.plan(start, goal)
        if best is None:
            continue
        path = planner.plan(start, goal)
        assert path is not None
        np.testing.assert_array_equal(path.points[0], start)
        np.testing.assert_array_equal(path.points[-1], goal)
        assert checker.path_collision_free(path.points)
        tolerance = 2.0 * exact.model.margin_m * (len(best.points) - 2) + 1e-9
        assert path.length_m >= best.length_m - tolerance
        solved += 1
    assert solved >= n // 4


def test_rrt_star_finds_collision_free_paths_on_the_small_map(small):
    pmap, planner, exact = small
    _check(pmap, planner, exact, 0.25, 40, seed=1)


def test_rrt_star_on_the_papers_small_map(shared_dir):
    pmap = load_map(shared_dir / "data" / "paper-small-map.json")
    planner = RRTStarPlanner(pmap, robot_radius_m=0.25, step_m=1.0)
    _check(pmap, planner, VisibilityGraphPlanner(pmap, robot_radius_m=0.25), 0.25, 40, seed=2)


def test_same_seed_same_path_whatever_the_query_order(small):
    pmap, planner, exact = small
    starts, goals = free_pairs(exact.model, pmap, 6, seed=3)
    forward = [planner.plan(s, g) for s, g in zip(starts, goals)]
    other = RRTStarPlanner(pmap, robot_radius_m=0.25, step_m=1.0, seed=0)
    backward = [other.plan(s, g) for s, g in zip(starts[::-1], goals[::-1])][::-1]
    for a, b in zip(forward, backward):
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a.points, b.points)
    reseeded = RRTStarPlanner(pmap, robot_radius_m=0.25, step_m=1.0, seed=1)
    changed = [reseeded.plan(s, g) for s, g in zip(starts, goals)]
    assert any(a is not None and b is not None and not np.array_equal(a.points, b.points)
               for a, b in zip(forward, changed))


def test_rrt_star_rejects_blocked_endpoints(small):
    pmap, planner, exact = small
    free_point = free_pairs(exact.model, pmap, 1, seed=4)[0][0]
    outside = np.array([pmap.bounds[2] + 1.0, pmap.bounds[3] + 1.0])
    assert planner.plan(outside, free_point) is None
    assert planner.plan(free_point, outside) is None


def test_tiny_time_limit_makes_a_long_search_fail():
    pmap = load_map("medium")
    unlimited = RRTStarPlanner(pmap, robot_radius_m=0.5, step_m=2.0, time_limit_ms=1e9)
    starts, goals = free_pairs(unlimited.model, pmap, 40, seed=5)
    order = np.argsort(-np.hypot(*(goals - starts).T))
    for k in order:
        path = unlimited.plan(starts[k], goals[k])
        if path is not None and unlimited.last_iterations > rrt_star.CHUNK_ITERATIONS:
            break
    else:
        pytest.fail("no query long enough to need two chunks")
    limited = RRTStarPlanner(pmap, robot_radius_m=0.5, step_m=2.0, time_limit_ms=1e-6)
    assert limited.plan(starts[k], goals[k]) is None


def test_iteration_cap_is_a_failure(small):
    pmap, _, exact = small
    capped = RRTStarPlanner(pmap, robot_radius_m=0.25, step_m=0.1, max_iterations=5)
    starts, goals = free_pairs(exact.model, pmap, 10, seed=6)
    far = int(np.argmax(np.hypot(*(goals - starts).T)))
    assert capped.plan(starts[far], goals[far]) is None
