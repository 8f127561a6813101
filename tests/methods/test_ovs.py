"""OVS (Section IV-A, Algorithm 1) against the released planner's lengths, checked with shapely."""

import functools
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from mrtpp.methods.ovs import OVSPlanner, ovs_search
from mrtpp.core.registry import path_planner

SQUARE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])


def _map(obstacles, bounds):
    return SimpleNamespace(obstacles=[np.asarray(o, dtype=float) for o in obstacles], bounds=bounds)


@functools.cache
def _paper(shared: Path) -> SimpleNamespace:
    """The large map, the fixture's pairs and reference lengths, and our planner's paths (computed once)."""
    data = json.loads((shared / "data" / "paper-large-map.json").read_text())
    fixture = json.loads((shared / "fixtures" / "ovs" / "paper-large-300-seed0.json").read_text())
    cases = fixture["cases"]
    case = SimpleNamespace(
        pmap=_map(data["obstacles"], tuple(data["bounds"])),
        radius=fixture["robot_radius"],
        starts=np.array([c["start"] for c in cases]),
        goals=np.array([c["goal"] for c in cases]),
        lengths=np.array([c["reference_ovs_length"] for c in cases]),
        waypoints=np.array([c["reference_ovs_waypoints"] for c in cases]),
    )
    case.planner = OVSPlanner(case.pmap, case.radius)
    case.paths = [case.planner.plan(s, g) for s, g in zip(case.starts, case.goals)]
    return case


@pytest.fixture
def paper(shared_dir):
    return _paper(shared_dir)


def _shapely_obstacles(pmap, offset_m):
    inflated = shapely.union_all(
        [
            shapely.Polygon(o).buffer(offset_m, join_style="mitre", mitre_limit=1e6)
            for o in pmap.obstacles
        ]
    )
    shapely.prepare(inflated)
    return inflated


def test_reproduces_reference_lengths(paper):
    paths = paper.paths
    assert all(p is not None for p in paths)
    lengths = np.array([p.length_m for p in paths])
    nodes = np.array([len(p.points) for p in paths])
    matches = np.abs(lengths - paper.lengths) <= 1e-2
    assert matches.sum() >= 0.95 * len(matches), f"{matches.sum()} of {len(matches)} match"
    assert abs(lengths.mean() / paper.lengths.mean() - 1.0) < 0.005
    assert (nodes == paper.waypoints).sum() >= 0.95 * len(nodes)


def test_paths_are_collision_free_by_shapely(paper):
    planner, paths = paper.planner, paper.paths
    inflated = _shapely_obstacles(paper.pmap, planner.model.collision_offset_m)
    for path, start, goal in zip(paths, paper.starts, paper.goals):
        np.testing.assert_array_equal(path.points[0], start)
        np.testing.assert_array_equal(path.points[-1], goal)
        assert not inflated.intersects(shapely.LineString(path.points))
        steps = np.diff(path.points, axis=0)
        assert path.length_m == pytest.approx(np.hypot(steps[:, 0], steps[:, 1]).sum())


def test_batch_lengths_equal_single_queries(paper):
    planner, paths = paper.planner, paper.paths
    batch = planner.plan_lengths(paper.starts, paper.goals)
    np.testing.assert_allclose(batch, [p.length_m for p in paths], rtol=0, atol=1e-9)


def test_obstacle_orientation_does_not_matter(paper):
    planner = paper.planner
    clockwise = _map([o[::-1] for o in paper.pmap.obstacles], paper.pmap.bounds)
    flipped = OVSPlanner(clockwise, paper.radius)
    a = planner.plan_lengths(paper.starts[:100], paper.goals[:100])
    b = flipped.plan_lengths(paper.starts[:100], paper.goals[:100])
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_free_line_is_a_single_segment():
    planner = OVSPlanner(_map([SQUARE + 40.0], (0.0, 0.0, 100.0, 100.0)))
    path = planner.plan((5.0, 5.0), (95.0, 20.0))
    np.testing.assert_array_equal(path.points, [[5.0, 5.0], [95.0, 20.0]])
    assert path.length_m == pytest.approx(np.hypot(90.0, 15.0))


def test_detour_around_one_obstacle_is_tight_and_free():
    pmap = _map([SQUARE * [1.0, 4.0] + [45.0, 30.0]], (0.0, 0.0, 100.0, 100.0))
    planner = OVSPlanner(pmap)
    path = planner.plan((20.0, 50.0), (80.0, 50.0))
    assert len(path.points) == 4
    inflated = _shapely_obstacles(pmap, planner.model.collision_offset_m)
    assert not inflated.intersects(shapely.LineString(path.points))
    # Over or under the 10 x 40 block, turning at two waypoints that lie e = 0.5 m beyond the
    # collision corners along the diagonal: 3.5 + 0.5 / sqrt(2) m out from each side.
    out = 3.5 + 0.5 / np.sqrt(2.0)
    assert path.length_m == pytest.approx(2 * np.hypot(25.0 - out, 20.0 + out) + 10.0 + 2 * out)
    reverse = planner.plan((80.0, 50.0), (20.0, 50.0))
    assert reverse.length_m == pytest.approx(path.length_m)


def test_blocked_start_or_goal_fails_cleanly():
    pmap = _map([SQUARE + 40.0], (0.0, 0.0, 100.0, 100.0))
    planner = OVSPlanner(pmap)
    assert planner.plan((45.0, 45.0), (5.0, 5.0)) is None
    assert planner.plan((5.0, 5.0), (37.0, 45.0)) is None  # within the 3.5 m collision offset
    assert planner.plan((5.0, 5.0), (36.5, 45.0)) is None  # on the collision boundary
    assert planner.plan((5.0, 5.0), (120.0, 5.0)) is None  # outside the bounds
    lengths = planner.plan_lengths(np.array([[45.0, 45.0], [5.0, 5.0]]), np.array([[5, 5], [95, 5.0]]))
    assert np.isnan(lengths[0]) and lengths[1] == pytest.approx(90.0)


def test_iteration_cap_turns_an_endless_search_into_none():
    # A closed courtyard of four walls: the point inside is free but unreachable, and the search
    # from it circles its sub-goals forever (the released code has no cap and never returns).
    walls = [
        [[20, 20], [80, 20], [80, 26], [20, 26]],
        [[20, 74], [80, 74], [80, 80], [20, 80]],
        [[20, 20], [26, 20], [26, 80], [20, 80]],
        [[74, 20], [80, 20], [80, 80], [74, 80]],
    ]
    planner = OVSPlanner(_map(walls, (0.0, 0.0, 100.0, 100.0)), max_iterations=500)
    m = planner.model
    raw = np.empty((len(m.waypoints) + 2, 2))
    arrays = (
        m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets,
        m.waypoints, m.waypoint_offsets, m.waypoint_canonical, raw,
    )
    # Outside in: every candidate is soon used up, a plain failure. Inside out: the cap.
    assert ovs_search(5.0, 50.0, 50.0, 50.0, 0.25, 500, *arrays) == 0
    assert ovs_search(50.0, 50.0, 5.0, 50.0, 0.25, 500, *arrays) == -1
    assert ovs_search(50.0, 50.0, 5.0, 50.0, 0.25, 5000, *arrays) == -1
    assert planner.plan((5.0, 50.0), (50.0, 50.0)) is None
    assert planner.plan((50.0, 50.0), (5.0, 50.0)) is None
    assert np.isnan(planner.plan_lengths(np.array([[5.0, 50.0]]), np.array([[50.0, 50.0]]))[0])


def test_registry_and_params():
    assert path_planner("ovs") is OVSPlanner
    planner = OVSPlanner(_map([SQUARE], (-10.0, -10.0, 20.0, 20.0)), robot_radius_m=1.0)
    assert planner.name == "ovs"
    assert planner.params == {"robot_radius_m": 1.0, "max_iterations": planner.max_iterations}
    with pytest.raises(ValueError):
        OVSPlanner(_map([SQUARE], (-10.0, -10.0, 20.0, 20.0)), max_iterations=0)
