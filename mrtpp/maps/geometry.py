"""Polygon geometry for obstacle inflation and collision tests (paper Section IV-A).

Mitred offsets, convex-vertex detection, closed segment-versus-edge tests and point-in-polygon (see
docs/reference-mode.md, 'Collision model'). The predicates are numba kernels over flat edge arrays, so
one call tests a segment against every obstacle edge, and other numba code (the planners) can call them:

``edge_start``, ``edge_end``
    (E, 2) float64, C-contiguous: every polygon edge, polygon after polygon.
``obstacle_edge_offsets``
    (O + 1,) int64: the edges of polygon ``o`` are ``[offsets[o], offsets[o + 1])``.
``obstacle_bbox``
    (O, 4) float64: ``xmin, ymin, xmax, ymax`` of each polygon.

Every segment test is *closed*: touching an edge (or an end point lying on it) counts as a hit.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numba import njit


def signed_area(vertices: np.ndarray) -> float:
    """Signed area of a simple polygon in m^2: positive when counter-clockwise."""
    v = np.asarray(vertices, dtype=np.float64)
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def offset_polygon(vertices: np.ndarray, distance_m: float) -> np.ndarray:
    """Mitred outward offset of a simple polygon (the inflation of Section IV-A).

    Every edge moves outward by exactly ``distance_m``; every vertex moves along its outward angle
    bisector by ``distance_m / sin(theta / 2)``, theta being the interior angle, i.e. to the
    intersection of its two moved edges. Works for either orientation and keeps vertex order and count.

    Parameters
    ----------
    vertices : (k, 2) array of polygon vertices in metres, not closed (first != last).
    distance_m : offset distance in metres (>= 0).

    Returns
    -------
    (k, 2) float64 array of the offset vertices, in the same order.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    n_in, n_out = _vertex_normals(v)
    scale = distance_m / (1.0 + np.einsum("ij,ij->i", n_in, n_out))
    return v + (n_in + n_out) * scale[:, None]


def bisector_offset_polygon(vertices: np.ndarray, distance_m: float, extra_m: float) -> np.ndarray:
    """Mitred offset by ``distance_m``, then every vertex a further ``extra_m`` along its bisector.

    Each vertex moves outward along its angle bisector by ``distance_m / sin(theta / 2) + extra_m``.
    This is how the released planner places its waypoint candidates (collision offset ``c``, then the
    margin ``e`` along the bisector), which differs from a mitred offset by ``c + e`` at every corner
    that is not straight: a waypoint lies exactly ``e`` from its collision-polygon corner.

    Parameters
    ----------
    vertices : (k, 2) array of polygon vertices in metres, either orientation.
    distance_m : mitred offset distance in metres (>= 0).
    extra_m : additional distance in metres along each vertex's outward bisector.

    Returns
    -------
    (k, 2) float64 array, same order as ``vertices``.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    n_in, n_out = _vertex_normals(v)
    bisector = n_in + n_out
    norm = np.hypot(bisector[:, 0], bisector[:, 1])
    mitre = distance_m * norm / (1.0 + np.einsum("ij,ij->i", n_in, n_out))
    return v + bisector * ((mitre + extra_m) / norm)[:, None]


def convex_vertices(vertices: np.ndarray) -> np.ndarray:
    """Which vertices of a simple polygon are convex (interior angle <= 180 degrees), any orientation.

    A vertex whose neighbours are collinear with it counts as convex, as in the released planner.

    Returns
    -------
    (k,) bool array.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
    orientation = 1.0 if signed_area(v) > 0.0 else -1.0
    d_in = v - np.roll(v, 1, axis=0)
    d_out = np.roll(v, -1, axis=0) - v
    turn = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    return orientation * turn >= 0.0


def _vertex_normals(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals of the edge arriving at and the edge leaving every vertex."""
    orientation = 1.0 if signed_area(v) > 0.0 else -1.0
    return (
        _outward_normals(v - np.roll(v, 1, axis=0), orientation),
        _outward_normals(np.roll(v, -1, axis=0) - v, orientation),
    )


def _outward_normals(edges: np.ndarray, orientation: float) -> np.ndarray:
    """Unit normals pointing out of a polygon of the given orientation (+1 counter-clockwise)."""
    length = np.hypot(edges[:, 0], edges[:, 1])
    return orientation * np.column_stack((edges[:, 1], -edges[:, 0])) / length[:, None]


def flatten_polygons(
    polygons: Sequence[np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Flat edge arrays of a polygon list, in the layout the kernels of this module expect.

    Returns
    -------
    edge_start, edge_end : (E, 2) float64, C-contiguous; edge i of polygon o runs from vertex i to i+1.
    obstacle_edge_offsets : (O + 1,) int64.
    obstacle_bbox : (O, 4) float64, ``xmin, ymin, xmax, ymax``.
    """
    arrays = [np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
    counts = np.array([len(a) for a in arrays], dtype=np.int64)
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    if arrays:
        edge_start = np.ascontiguousarray(np.concatenate(arrays))
        edge_end = np.ascontiguousarray(np.concatenate([np.roll(a, -1, axis=0) for a in arrays]))
        bbox = np.array([[*a.min(axis=0), *a.max(axis=0)] for a in arrays], dtype=np.float64)
    else:
        edge_start = np.zeros((0, 2))
        edge_end = np.zeros((0, 2))
        bbox = np.zeros((0, 4))
    return edge_start, edge_end, offsets, bbox


@njit(cache=True)
def segment_hits_segment(
    px: float, py: float, qx: float, qy: float, ax: float, ay: float, bx: float, by: float
) -> bool:
    """Closed test: does segment p-q cross or touch segment a-b?

    Bounding-box rejection, then the two cross-product sign tests with ``<= 0``.
    """
    if max(px, qx) < min(ax, bx) or max(ax, bx) < min(px, qx):
        return False
    if max(py, qy) < min(ay, by) or max(ay, by) < min(py, qy):
        return False
    ux = qx - px
    uy = qy - py
    c1 = (ux * (ay - py) - (ax - px) * uy) * (ux * (by - py) - (bx - px) * uy)
    if c1 > 0.0:
        return False
    wx = bx - ax
    wy = by - ay
    c2 = (wx * (py - ay) - (px - ax) * wy) * (wx * (qy - ay) - (qx - ax) * wy)
    return c2 <= 0.0


@njit(cache=True)
def segment_hits_edge_range(
    px: float,
    py: float,
    qx: float,
    qy: float,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    lo: int,
    hi: int,
) -> bool:
    """Closed test of segment p-q against the edges ``[lo, hi)``."""
    for i in range(lo, hi):
        if segment_hits_segment(
            px, py, qx, qy, edge_start[i, 0], edge_start[i, 1], edge_end[i, 0], edge_end[i, 1]
        ):
            return True
    return False


@njit(cache=True)
def segment_hits_obstacle(
    px: float,
    py: float,
    qx: float,
    qy: float,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
    o: int,
) -> bool:
    """Closed test of segment p-q against the edges of polygon ``o`` (bounding box first)."""
    if max(px, qx) < obstacle_bbox[o, 0] or min(px, qx) > obstacle_bbox[o, 2]:
        return False
    if max(py, qy) < obstacle_bbox[o, 1] or min(py, qy) > obstacle_bbox[o, 3]:
        return False
    return segment_hits_edge_range(
        px, py, qx, qy, edge_start, edge_end, obstacle_edge_offsets[o], obstacle_edge_offsets[o + 1]
    )


@njit(cache=True)
def segment_hits_any_edge(
    px: float,
    py: float,
    qx: float,
    qy: float,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
) -> bool:
    """Closed test of segment p-q against every polygon edge: True when it crosses or touches one."""
    for o in range(obstacle_bbox.shape[0]):
        if segment_hits_obstacle(
            px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, o
        ):
            return True
    return False


@njit(cache=True)
def point_in_polygon_closed(
    x: float, y: float, edge_start: np.ndarray, edge_end: np.ndarray, lo: int, hi: int
) -> bool:
    """Is point (x, y) inside or on the boundary of the polygon whose edges are ``[lo, hi)``?"""
    inside = False
    for i in range(lo, hi):
        ax = edge_start[i, 0]
        ay = edge_start[i, 1]
        bx = edge_end[i, 0]
        by = edge_end[i, 1]
        if min(ax, bx) <= x <= max(ax, bx) and min(ay, by) <= y <= max(ay, by):
            if (bx - ax) * (y - ay) - (x - ax) * (by - ay) == 0.0:
                return True
        if (ay > y) != (by > y):
            x_cross = ax + (y - ay) * (bx - ax) / (by - ay)
            if x < x_cross:
                inside = not inside
    return inside


@njit(cache=True)
def point_hits_any_polygon(
    x: float,
    y: float,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
) -> bool:
    """Is point (x, y) inside or on the boundary of any polygon?"""
    for o in range(obstacle_bbox.shape[0]):
        if x < obstacle_bbox[o, 0] or x > obstacle_bbox[o, 2]:
            continue
        if y < obstacle_bbox[o, 1] or y > obstacle_bbox[o, 3]:
            continue
        if point_in_polygon_closed(
            x, y, edge_start, edge_end, obstacle_edge_offsets[o], obstacle_edge_offsets[o + 1]
        ):
            return True
    return False


@njit(cache=True)
def segments_hit_any_edge(
    starts: np.ndarray,
    ends: np.ndarray,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
) -> np.ndarray:
    """Batch form of :func:`segment_hits_any_edge`: (N,) bool for segments ``starts[i] - ends[i]``."""
    n = starts.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = segment_hits_any_edge(
            starts[i, 0], starts[i, 1], ends[i, 0], ends[i, 1],
            edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
        )
    return out


@njit(cache=True)
def points_hit_any_polygon(
    points: np.ndarray,
    edge_start: np.ndarray,
    edge_end: np.ndarray,
    obstacle_bbox: np.ndarray,
    obstacle_edge_offsets: np.ndarray,
) -> np.ndarray:
    """Batch form of :func:`point_hits_any_polygon`: (N,) bool."""
    n = points.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = point_hits_any_polygon(
            points[i, 0], points[i, 1], edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
        )
    return out
