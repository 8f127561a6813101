"""The collision model every planner shares (mrtpp/planning/collision.py) and the shared shortcut smoothing."""

import numpy as np

from mrtpp.planning.collision import CollisionModel
from mrtpp.planning.smoothing import shortcut

SQUARE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
# L-shape, counter-clockwise; vertex 3 (10, 10) is the reflex one.
L_SHAPE = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [10.0, 10.0], [10.0, 20.0], [0.0, 20.0]])


def test_collision_model_layout():
    obstacles = [SQUARE + [20.0, 20.0], L_SHAPE[::-1] + [50.0, 50.0], SQUARE + [40.0, 88.0]]
    model = CollisionModel(obstacles, (0.0, 0.0, 100.0, 100.0), robot_radius_m=2.5)
    assert (model.margin_m, model.collision_offset_m, model.waypoint_offset_m) == (0.5, 3.5, 4.0)
    assert model.edge_start.flags.c_contiguous and model.edge_start.dtype == np.float64
    np.testing.assert_array_equal(model.obstacle_edge_offsets, [0, 4, 10, 14])
    np.testing.assert_array_equal(model.edge_obstacle, [0] * 4 + [1] * 6 + [2] * 4)
    for o, poly in enumerate(model.collision_polygons):
        lo, hi = model.obstacle_edge_offsets[o], model.obstacle_edge_offsets[o + 1]
        np.testing.assert_array_equal(model.edge_start[lo:hi], poly)
        np.testing.assert_array_equal(model.edge_end[lo:hi], np.roll(poly, -1, axis=0))
        np.testing.assert_array_equal(model.obstacle_bbox[o], [*poly.min(0), *poly.max(0)])
        assert model.waypoint_polygons[o].shape == poly.shape
    # Square 0: 4 waypoints; L-shape: 5 convex; square 2: its top waypoints lie beyond y = 100.
    np.testing.assert_array_equal(model.waypoint_obstacle, [0] * 4 + [1] * 5 + [2] * 2)
    np.testing.assert_array_equal(model.waypoint_offsets, [0, 4, 9, 11])
    assert (model.waypoints[:, 1] < 100.0).all()
    assert model.points_free(model.waypoints).all()
    corner = model.collision_polygons[0][0]
    np.testing.assert_allclose(np.linalg.norm(model.waypoints[0] - corner), 0.5)


def test_collision_model_predicates():
    model = CollisionModel([SQUARE + [20.0, 20.0]], (0.0, 0.0, 100.0, 100.0))
    assert model.segment_free((0, 0), (100, 10))
    assert not model.segment_free((0, 25), (100, 25))
    assert not model.segment_free((0, 16.5), (100, 16.5))  # touches the bottom collision edge
    assert model.segment_free((0, 16.4), (100, 16.4))
    starts = np.array([[0, 0], [0, 25], [0, 16.5]])
    ends = np.array([[100, 10], [100, 25], [100, 16.5]])
    np.testing.assert_array_equal(model.segments_free(starts, ends), [True, False, False])
    assert not model.point_free((25, 25))
    assert not model.point_free((16.5, 25))  # on the collision boundary
    assert model.point_free((16.4, 25))
    assert not model.point_free((-1, 25))  # outside the bounds
    np.testing.assert_array_equal(
        model.points_free(np.array([[25, 25], [16.5, 25], [16.4, 25], [-1, 25]])),
        [False, False, True, False],
    )


def test_shortcut_jumps_to_the_farthest_visible_node():
    model = CollisionModel([SQUARE + [20.0, 20.0]], (0.0, 0.0, 100.0, 100.0))
    free_line = np.array([[0, 0], [5, 1], [10, 0], [15, 2], [20, 0]], dtype=float)
    np.testing.assert_array_equal(shortcut(free_line, model), free_line[[0, -1]])
    around = np.array([[25, 5], [40, 10], [40, 40], [25, 45]], dtype=float)
    smoothed = shortcut(around, model)
    np.testing.assert_array_equal(smoothed, around[[0, 1, 2, 3]])
    detour = np.array([[0, 5], [10, 5], [40, 5], [40, 40], [40, 50], [35, 50]], dtype=float)
    np.testing.assert_array_equal(shortcut(detour, model), detour[[0, 2, 5]])
