"""The exact visibility-graph planner: collision-free, optimal, never longer than OVS."""

import functools
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner
from mrtpp.planning.check import ShapelyCollisionCheck
from mrtpp.core.registry import path_planner

# A right-angle corner's waypoint lies c / sin(45 deg) + e out along the diagonal,
# i.e. c + e / sqrt(2) along each axis.
CORNER = 3.5 + 0.5 / math.sqrt(2.0)


def _map(obstacles, bounds):
    return SimpleNamespace(obstacles=[np.asarray(o, dtype=float) for o in obstacles], bounds=bounds)


def _box(xmin, ymin, xmax, ymax):
    return [[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]


@functools.cache
def _paper(shared: Path) -> SimpleNamespace:
    """The large map, the fixture's pairs, their reference OVS lengths and the exact planner."""
    data = json.loads((shared / "data" / "paper-large-map.json").read_text())
    fixture = json.loads((shared / "fixtures" / "ovs" / "paper-large-300-seed0.json").read_text())
    cases = fixture["cases"]
    pmap = _map(data["obstacles"], tuple(data["bounds"]))
    planner = VisibilityGraphPlanner(pmap, fixture["robot_radius"])
    rng = np.random.default_rng(7)
    candidates = rng.uniform(data["bounds"][:2], data["bounds"][2:], size=(400, 2))
    return SimpleNamespace(
        pmap=pmap,
        planner=planner,
        starts=np.array([c["start"] for c in cases]),
        goals=np.array([c["goal"] for c in cases]),
        reference=np.array([c["reference_ovs_length"] for c in cases]),
        random_points=candidates[planner.model.points_free(candidates)][:120],
    )


@pytest.fixture
def paper(shared_dir):
    return _paper(shared_dir)


def test_registered_as_exact():
    assert path_planner("exact") is VisibilityGraphPlanner
    planner = VisibilityGraphPlanner(_map([_box(0, 0, 10, 10)], (-50, -50, 60, 60)), 2.5)
    assert planner.name == "exact"
    assert planner.params == {"robot_radius_m": 2.5}


def test_square_detour_matches_hand_computed_optimum():
    planner = VisibilityGraphPlanner(_map([_box(0, 0, 10, 10)], (-50, -50, 60, 60)))
    path = planner.plan((-20.0, 5.0), (30.0, 5.0))
    # Over (or under) the square: start, both near corners' waypoints, goal.
    leg = math.hypot(20.0 - CORNER, 5.0 + CORNER)
    expected = 2.0 * leg + 10.0 + 2.0 * CORNER
    assert len(path.points) == 4
    assert path.length_m == pytest.approx(expected, rel=1e-12)
    assert abs(path.points[1, 1] - 5.0) == pytest.approx(5.0 + CORNER)


def test_shortcut_past_a_hidden_waypoint_matches_hand_computed_optimum():
    # B is 2 m right of A and taller: A's right-hand waypoints lie inside B's collision polygon.
    a, b = _box(0, 0, 10, 10), _box(12, -10, 22, 20)
    planner = VisibilityGraphPlanner(_map([a, b], (-50, -50, 80, 80)))
    hidden = np.array([[10.0 + CORNER, 10.0 + CORNER], [10.0 + CORNER, -CORNER]])
    for h in hidden:
        assert any(np.allclose(w, h) for w in planner.model.waypoints)
        assert not any(np.allclose(node, h) for node in planner.nodes)
    path = planner.plan((-20.0, 5.0), (42.0, 5.0))
    # Start sees B's top-left waypoint over A, then along B's top, then down to the goal.
    top = 20.0 + CORNER
    left, right = 12.0 - CORNER, 22.0 + CORNER
    expected = (
        math.hypot(left + 20.0, top - 5.0) + (right - left) + math.hypot(42.0 - right, top - 5.0)
    )
    assert len(path.points) == 4
    assert path.length_m == pytest.approx(expected, rel=1e-12)


def test_direct_segment_when_free():
    planner = VisibilityGraphPlanner(_map([_box(0, 0, 10, 10)], (-50, -50, 60, 60)))
    path = planner.plan((-20.0, 20.0), (30.0, 20.0))
    assert len(path.points) == 2
    assert path.length_m == pytest.approx(50.0)
    assert planner.length_matrix(np.array([[-20.0, 20.0]]), np.array([[30.0, 20.0]]))[0, 0] == 50.0


def test_blocked_or_enclosed_points_fail():
    walls = [_box(0, 0, 100, 5), _box(0, 95, 100, 100), _box(0, 0, 5, 100), _box(95, 0, 100, 100)]
    planner = VisibilityGraphPlanner(_map(walls, (-50, -50, 150, 150)))
    inside, outside, in_wall = (50.0, 50.0), (-30.0, 50.0), (2.0, 50.0)
    assert planner.model.point_free(inside)
    assert planner.plan(inside, outside) is None
    assert planner.plan(in_wall, outside) is None
    assert planner.plan(outside, (200.0, 0.0)) is None
    sources, targets = np.array([inside, outside, in_wall]), np.array([outside, inside])
    matrix = planner.length_matrix(sources, targets)
    assert np.isnan(matrix[[0, 1, 2], [0, 1, 0]]).all() and np.isnan(matrix[2]).all()
    assert matrix[0, 1] == 0.0 and matrix[1, 0] == 0.0
    pairs = planner.plan_lengths(np.array([inside, outside]), np.array([outside, outside]))
    assert np.isnan(pairs[0]) and pairs[1] == 0.0


def test_paths_collision_free_by_shapely(paper):
    check = ShapelyCollisionCheck(paper.pmap, 2.5)
    pts = paper.random_points
    pairs = list(zip(paper.starts, paper.goals)) + list(zip(pts[:60], pts[60:]))
    for start, goal in pairs:
        path = paper.planner.plan(start, goal)
        assert path is not None
        assert check.path_collision_free(path.points)
        np.testing.assert_array_equal(path.points[[0, -1]], [start, goal])


def test_plan_matches_batch_forms(paper):
    planner = paper.planner
    starts, goals = paper.starts[:100], paper.goals[:100]
    matrix = planner.length_matrix(starts, goals)
    rng = np.random.default_rng(3)
    for i, j in rng.integers(0, 100, size=(60, 2)):
        assert planner.plan(starts[i], goals[j]).length_m == pytest.approx(matrix[i, j], rel=1e-9)
    np.testing.assert_allclose(planner.plan_lengths(starts, goals), np.diag(matrix), rtol=1e-9)


def test_length_matrix_is_a_metric(paper):
    points = paper.random_points
    d = paper.planner.length_matrix(points, points)
    assert np.isfinite(d).all()
    np.testing.assert_array_equal(np.diag(d), 0.0)
    np.testing.assert_allclose(d, d.T, rtol=1e-9)
    via = (d[:, :, None] + d[None, :, :]).min(axis=1)
    assert (d <= via * (1 + 1e-9)).all()
    straight = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    assert (d >= straight * (1 - 1e-12)).all()


def test_never_longer_than_reference_ovs(paper):
    exact = paper.planner.plan_lengths(paper.starts, paper.goals)
    assert (exact <= paper.reference * (1 + 1e-6) + 5e-4).all()


def test_never_longer_than_our_ovs(paper):
    try:
        from mrtpp.methods.ovs import OVSPlanner
    except ImportError:
        pytest.skip("mrtpp.methods.ovs is not importable yet")
    ovs = OVSPlanner(paper.pmap)
    pts = paper.random_points
    starts = np.vstack([paper.starts, pts[:60]])
    goals = np.vstack([paper.goals, pts[60:]])
    exact = paper.planner.plan_lengths(starts, goals)
    for start, goal, best in zip(starts, goals, exact):
        path = ovs.plan(start, goal)
        assert path is not None
        assert best <= path.length_m * (1 + 1e-9)
