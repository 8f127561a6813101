"""The collision model every path planner shares (paper Section IV-A; docs/reference-mode.md, 'Collision model').

Obstacles are inflated for a disc robot of radius ``r`` with a margin ``e = min(r / 5, 1.2)``:
collision polygons are the mitred offsets by ``c = r + 2e``; waypoint candidates are the convex vertices
moved a further ``e`` along their bisectors, so a path turning at a waypoint keeps clear of every
collision polygon. Touching a collision polygon counts as a collision.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from mrtpp.maps.geometry import (
    bisector_offset_polygon,
    convex_vertices,
    flatten_polygons,
    offset_polygon,
    point_hits_any_polygon,
    points_hit_any_polygon,
    segment_hits_any_edge,
    segments_hit_any_edge,
)


class CollisionModel:
    """Inflated obstacles, waypoint candidates and closed collision tests for one map and robot.

    Parameters
    ----------
    obstacles : simple polygons, each a (k, 2) array of vertices in metres, any orientation.
    bounds : workspace ``(xmin, ymin, xmax, ymax)`` in metres.
    robot_radius_m : robot disc radius ``r`` in metres.

    Attributes
    ----------
    margin_m : ``e = min(r / 5, 1.2)``.
    collision_offset_m : ``c = r + 2e``, the offset of the collision polygons.
    waypoint_offset_m : ``c + e``, the clearance of a waypoint from its obstacle's edges at a straight
        corner (at a sharper corner a waypoint lies ``e`` beyond the collision-polygon corner).
    collision_polygons, waypoint_polygons : per obstacle, (k, 2) arrays in the obstacle's vertex order.
    convex : per obstacle, (k,) bool, convex vertices.
    edge_start, edge_end, edge_obstacle, obstacle_edge_offsets, obstacle_bbox : flat arrays of every
        collision-polygon edge, see :mod:`mrtpp.maps.geometry`.
    waypoints : (W, 2) usable candidates: convex waypoint vertices strictly inside ``bounds``, grouped by
        obstacle in obstacle order, vertex order within an obstacle.
    waypoint_obstacle : (W,) int64, the obstacle of each waypoint.
    waypoint_offsets : (O + 1,) int64, the waypoints of obstacle ``o`` are ``[off[o], off[o + 1])``.
    waypoint_canonical : (W,) int64, the first waypoint index at the same coordinates (so coincident
        vertices of touching obstacles count as one path node).
    """

    def __init__(
        self,
        obstacles: Sequence[np.ndarray],
        bounds: tuple[float, float, float, float],
        robot_radius_m: float = 2.5,
    ) -> None:
        if not robot_radius_m > 0.0:
            raise ValueError(f"robot_radius_m must be positive, got {robot_radius_m}")
        polygons = [np.asarray(o, dtype=np.float64).reshape(-1, 2) for o in obstacles]
        for index, polygon in enumerate(polygons):
            if len(polygon) < 3:
                raise ValueError(f"obstacle {index} has fewer than 3 vertices")
        self.bounds = tuple(float(b) for b in bounds)
        self.robot_radius_m = float(robot_radius_m)
        self.margin_m = min(self.robot_radius_m / 5.0, 1.2)
        self.collision_offset_m = self.robot_radius_m + 2.0 * self.margin_m
        self.waypoint_offset_m = self.collision_offset_m + self.margin_m

        self.collision_polygons = [offset_polygon(p, self.collision_offset_m) for p in polygons]
        self.waypoint_polygons = [
            bisector_offset_polygon(p, self.collision_offset_m, self.margin_m) for p in polygons
        ]
        self.convex = [convex_vertices(p) for p in polygons]

        self.edge_start, self.edge_end, self.obstacle_edge_offsets, self.obstacle_bbox = (
            flatten_polygons(self.collision_polygons)
        )
        self.edge_obstacle = np.repeat(
            np.arange(len(polygons), dtype=np.int64), np.diff(self.obstacle_edge_offsets)
        )
        self._build_waypoints()

    @classmethod
    def from_map(cls, pmap, robot_radius_m: float = 2.5) -> "CollisionModel":
        """Model of a map object with ``.obstacles`` (list of (k, 2) arrays) and ``.bounds``."""
        return cls(pmap.obstacles, tuple(pmap.bounds), robot_radius_m)

    def _build_waypoints(self) -> None:
        xmin, ymin, xmax, ymax = self.bounds
        chosen, owner = [], []
        for o, (vertices, convex) in enumerate(zip(self.waypoint_polygons, self.convex)):
            inside = (
                (vertices[:, 0] > xmin) & (vertices[:, 0] < xmax)
                & (vertices[:, 1] > ymin) & (vertices[:, 1] < ymax)
            )
            keep = convex & inside
            chosen.append(vertices[keep])
            owner.append(np.full(int(keep.sum()), o, dtype=np.int64))
        self.waypoints = np.ascontiguousarray(np.concatenate(chosen)) if chosen else np.zeros((0, 2))
        self.waypoint_obstacle = np.concatenate(owner) if owner else np.zeros(0, dtype=np.int64)
        self.waypoint_offsets = np.searchsorted(
            self.waypoint_obstacle, np.arange(len(self.collision_polygons) + 1)
        ).astype(np.int64)
        _, first, inverse = np.unique(self.waypoints, axis=0, return_index=True, return_inverse=True)
        self.waypoint_canonical = first[inverse.reshape(-1)].astype(np.int64)

    def segment_free(self, p: Sequence[float], q: Sequence[float]) -> bool:
        """True when the closed segment p-q crosses or touches no collision-polygon edge."""
        return not segment_hits_any_edge(
            float(p[0]), float(p[1]), float(q[0]), float(q[1]),
            self.edge_start, self.edge_end, self.obstacle_bbox, self.obstacle_edge_offsets,
        )

    def segments_free(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """(N,) bool, :meth:`segment_free` for every pair ``starts[i], ends[i]``."""
        starts = np.ascontiguousarray(starts, dtype=np.float64).reshape(-1, 2)
        ends = np.ascontiguousarray(ends, dtype=np.float64).reshape(-1, 2)
        return ~segments_hit_any_edge(
            starts, ends, self.edge_start, self.edge_end, self.obstacle_bbox,
            self.obstacle_edge_offsets,
        )

    def point_free(self, p: Sequence[float]) -> bool:
        """True when p is inside the bounds (closed) and not inside or on any collision polygon."""
        x, y = float(p[0]), float(p[1])
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return False
        return not point_hits_any_polygon(
            x, y, self.edge_start, self.edge_end, self.obstacle_bbox, self.obstacle_edge_offsets
        )

    def points_free(self, pts: np.ndarray) -> np.ndarray:
        """(N,) bool, :meth:`point_free` for every row of ``pts``."""
        pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
        xmin, ymin, xmax, ymax = self.bounds
        inside = (
            (pts[:, 0] >= xmin) & (pts[:, 0] <= xmax) & (pts[:, 1] >= ymin) & (pts[:, 1] <= ymax)
        )
        hit = points_hit_any_polygon(
            pts, self.edge_start, self.edge_end, self.obstacle_bbox, self.obstacle_edge_offsets
        )
        return inside & ~hit
