"""The geometry kernels (mrtpp/maps/geometry.py): mitred offsets, convexity, closed segment and point tests."""

import math

import numpy as np
import pytest
import shapely

from mrtpp.maps.geometry import (
    bisector_offset_polygon,
    convex_vertices,
    flatten_polygons,
    offset_polygon,
    point_in_polygon_closed,
    segment_hits_any_edge,
    segment_hits_segment,
    signed_area,
)

SQUARE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
# L-shape, counter-clockwise; vertex 3 (10, 10) is the reflex one.
L_SHAPE = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 10.0], [10.0, 10.0], [10.0, 20.0], [0.0, 20.0]])
# An irregular concave polygon (a notch at vertex 2), counter-clockwise.
ARROW = np.array([[0.0, 0.0], [12.0, 3.0], [6.0, 6.0], [11.0, 12.0], [-2.0, 9.0]])


def _edge_lines(poly):
    """(point, unit direction) of every edge."""
    nxt = np.roll(poly, -1, axis=0)
    d = nxt - poly
    return poly, d / np.hypot(d[:, 0], d[:, 1])[:, None]


@pytest.mark.parametrize("poly", [SQUARE, L_SHAPE, ARROW])
@pytest.mark.parametrize("reverse", [False, True])
def test_offset_moves_every_edge_by_exactly_the_distance(poly, reverse):
    poly = poly[::-1].copy() if reverse else poly
    out = offset_polygon(poly, 3.5)
    assert out.shape == poly.shape
    (p0, u0), (p1, u1) = _edge_lines(poly), _edge_lines(out)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", u0, u1)), 1.0, atol=1e-12)
    rel = p1 - p0
    distance = np.abs(rel[:, 0] * u0[:, 1] - rel[:, 1] * u0[:, 0])
    np.testing.assert_allclose(distance, 3.5, atol=1e-9)
    assert abs(signed_area(out)) > abs(signed_area(poly))


def test_offset_of_square_and_l_shape():
    np.testing.assert_allclose(
        offset_polygon(SQUARE, 1.0), [[-1, -1], [11, -1], [11, 11], [-1, 11]], atol=1e-12
    )
    np.testing.assert_allclose(
        offset_polygon(L_SHAPE, 2.0),
        [[-2, -2], [22, -2], [22, 12], [12, 12], [12, 22], [-2, 22]],
        atol=1e-12,
    )
    np.testing.assert_allclose(offset_polygon(SQUARE[::-1], 1.0), offset_polygon(SQUARE, 1.0)[::-1])


@pytest.mark.parametrize("poly", [SQUARE, L_SHAPE, ARROW])
def test_offset_matches_shapely_mitre_buffer(poly):
    ours = shapely.Polygon(offset_polygon(poly, 3.5))
    theirs = shapely.Polygon(poly).buffer(3.5, join_style="mitre", mitre_limit=1e6)
    assert ours.symmetric_difference(theirs).area < 1e-6


def test_vertex_moves_along_bisector_by_distance_over_half_angle_sine():
    out = offset_polygon(ARROW, 2.0)
    for i in range(len(ARROW)):
        a, v, b = ARROW[i - 1], ARROW[i], ARROW[(i + 1) % len(ARROW)]
        ua, ub = (a - v) / np.linalg.norm(a - v), (b - v) / np.linalg.norm(b - v)
        theta = math.acos(np.clip(ua @ ub, -1, 1))
        assert np.linalg.norm(out[i] - v) == pytest.approx(2.0 / math.sin(theta / 2), rel=1e-12)


def test_bisector_offset_adds_the_extra_along_the_bisector():
    mitred = offset_polygon(ARROW, 3.5)
    out = bisector_offset_polygon(ARROW, 3.5, 0.5)
    step = np.linalg.norm(out - ARROW, axis=1) - np.linalg.norm(mitred - ARROW, axis=1)
    np.testing.assert_allclose(step, 0.5, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(out - mitred, axis=1), 0.5, atol=1e-12)
    # A straight vertex: the bisector offset equals the plain offset by the sum.
    straight = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])
    np.testing.assert_allclose(
        bisector_offset_polygon(straight, 3.5, 0.5)[1], offset_polygon(straight, 4.0)[1]
    )


@pytest.mark.parametrize("reverse", [False, True])
def test_convexity_of_concave_polygons_either_orientation(reverse):
    for poly, reflex in ((L_SHAPE, 3), (ARROW, 2)):
        p = poly[::-1].copy() if reverse else poly
        expected = np.ones(len(p), dtype=bool)
        expected[len(p) - 1 - reflex if reverse else reflex] = False
        np.testing.assert_array_equal(convex_vertices(p), expected)
    assert convex_vertices(SQUARE).all()


@pytest.mark.parametrize(
    "seg, edge, hit",
    [
        (((0, 0), (10, 10)), ((0, 10), (10, 0)), True),  # crossing
        (((0, 0), (5, 5)), ((5, 5), (10, 0)), True),  # touching at an end point
        (((0, 0), (10, 0)), ((5, 0), (5, 5)), True),  # T: edge end on the segment
        (((0, 0), (10, 0)), ((5, 0), (15, 0)), True),  # collinear overlap
        (((0, 0), (4, 0)), ((5, 0), (15, 0)), False),  # collinear, disjoint
        (((0, 0), (10, 0)), ((0, 1), (10, 1)), False),  # parallel
        (((0, 0), (10, 10)), ((6, 4), (10, 0)), False),  # bounding boxes overlap, no contact
        (((0, 0), (1, 1)), ((5, 5), (6, 7)), False),  # far apart
    ],
)
def test_segment_hits_segment_is_closed(seg, edge, hit):
    (px, py), (qx, qy) = seg
    (ax, ay), (bx, by) = edge
    assert segment_hits_segment(px, py, qx, qy, ax, ay, bx, by) is hit
    assert segment_hits_segment(qx, qy, px, py, bx, by, ax, ay) is hit
    assert segment_hits_segment(ax, ay, bx, by, px, py, qx, qy) is hit


def test_point_in_polygon_closed():
    es, ee, off, _ = flatten_polygons([L_SHAPE])
    lo, hi = off[0], off[1]
    assert point_in_polygon_closed(5.0, 5.0, es, ee, lo, hi)
    assert not point_in_polygon_closed(15.0, 15.0, es, ee, lo, hi)  # in the notch
    assert point_in_polygon_closed(15.0, 10.0, es, ee, lo, hi)  # on an edge
    assert point_in_polygon_closed(10.0, 10.0, es, ee, lo, hi)  # on the reflex vertex
    assert point_in_polygon_closed(0.0, 20.0, es, ee, lo, hi)  # on a convex vertex
    assert not point_in_polygon_closed(-0.1, 5.0, es, ee, lo, hi)


def test_any_edge_test_agrees_with_shapely_on_random_segments():
    polys = [L_SHAPE + [30.0, 0.0], ARROW, SQUARE + [5.0, 30.0]]
    es, ee, off, bbox = flatten_polygons(polys)
    boundary = shapely.union_all([shapely.Polygon(p).exterior for p in polys])
    rng = np.random.default_rng(3)
    for p, q in rng.uniform(-10, 55, size=(500, 2, 2)):
        expected = boundary.intersects(shapely.LineString([p, q]))
        assert segment_hits_any_edge(p[0], p[1], q[0], q[1], es, ee, bbox, off) is expected
