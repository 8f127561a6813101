"""Exact shortest paths over the shared collision model: the visibility-graph optimum (``exact``).

What it computes
    For a start ``s`` and a goal ``g``, the shortest polyline from ``s`` to ``g`` whose interior
    vertices are waypoints of :class:`~mrtpp.planning.collision.CollisionModel` (the convex obstacle
    vertices moved out past the collision polygons, paper Section IV-A) and each of whose segments
    passes the model's closed collision test (docs/reference-mode.md, 'Collision model'). The graph nodes are
    the usable waypoints that are themselves free, one per distinct position: a waypoint inside or
    on another obstacle's collision polygon cannot be reached by a free segment from a free point,
    so dropping it loses no path.

Why it is the optimum the path-quality figures (Section V-A) are measured against
    OVS (Section IV-A, Algorithm 1) returns such a polyline: its nodes are the start, the goal and
    waypoints from the same list, and each of its segments passed the same numba kernel
    (:func:`mrtpp.geometry.segment_hits_any_edge`) in the direction OVS happened to search. Here two
    points are joined when that kernel finds the segment free in *at least one* direction (rounding
    can make the two directions disagree on a grazing segment), so every path OVS can return is a
    path of this graph and ``exact`` is never longer. Within the graph the answer is exact: the
    straight segment when it is free (no polyline is shorter), otherwise the minimum over a first
    node ``u`` and a last node ``v`` of ``|s u| + D(u, v) + |v g|``, with ``D`` the all-pairs
    Dijkstra distances between nodes.

Complexity
    ``W`` nodes, ``E`` collision-polygon edges; one segment test is ``O(E)`` at worst, usually far
    less because polygon bounding boxes reject most obstacles. Building the planner: ``W^2 / 2``
    segment tests and Dijkstra from every node, ``O(W^3 log W)`` at worst. ``length_matrix`` for
    ``n`` sources and ``m`` targets: ``(n + m) W + n m`` segment tests, then ``O(n k W + n m k)``
    min-plus work, ``k`` being the number of nodes a point sees. ``plan`` is the same with
    ``n = m = 1`` plus the walk along Dijkstra's predecessors.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numba import njit
from scipy.sparse.csgraph import csgraph_from_dense, shortest_path

from mrtpp.geometry import segment_hits_any_edge
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel


@njit(cache=True)
def _segment_visible(px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets):
    """True when the shared closed test finds p-q free in at least one of its two directions."""
    if not segment_hits_any_edge(
        px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
    ):
        return True
    return not segment_hits_any_edge(
        qx, qy, px, py, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
    )


@njit(cache=True)
def leg_lengths_kernel(
    points, others, symmetric, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
):
    """(n, m) straight lengths in metres of the segments ``points[i] - others[j]``; inf if hidden.

    With ``symmetric`` (``points`` and ``others`` are the same array) only ``j >= i`` is tested.
    """
    n = points.shape[0]
    m = others.shape[0]
    out = np.full((n, m), np.inf)
    for i in range(n):
        px = points[i, 0]
        py = points[i, 1]
        for j in range(i if symmetric else 0, m):
            qx = others[j, 0]
            qy = others[j, 1]
            if _segment_visible(
                px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                d = math.sqrt((qx - px) * (qx - px) + (qy - py) * (qy - py))
                out[i, j] = d
                if symmetric:
                    out[j, i] = d
    return out


@njit(cache=True)
def _to_nodes_kernel(first_leg, node_dist):
    """(n, W): shortest length from point ``i`` to node ``v`` through its visible first node."""
    n, w = first_leg.shape
    out = np.full((n, w), np.inf)
    for i in range(n):
        for u in range(w):
            a = first_leg[i, u]
            if not a < np.inf:
                continue
            for v in range(w):
                d = a + node_dist[u, v]
                if d < out[i, v]:
                    out[i, v] = d
    return out


@njit(cache=True)
def _combine_kernel(direct, to_nodes, last_leg):
    """(n, m): the direct length where free, else min over v of ``to_nodes[i, v] + last_leg[j, v]``.

    Inf where neither exists.
    """
    n, m = direct.shape
    out = direct.copy()
    for j in range(m):
        seen = np.flatnonzero(last_leg[j] < np.inf)
        for i in range(n):
            if out[i, j] < np.inf:
                continue
            best = np.inf
            for v in seen:
                d = to_nodes[i, v] + last_leg[j, v]
                if d < best:
                    best = d
            out[i, j] = best
    return out


@njit(cache=True)
def pair_lengths_kernel(
    starts, goals, nodes, node_dist, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
):
    """(N,) shortest lengths in metres of ``starts[k] -> goals[k]``; inf where unreachable."""
    n = starts.shape[0]
    w = nodes.shape[0]
    out = np.full(n, np.inf)
    first = np.empty(w)
    for k in range(n):
        sx = starts[k, 0]
        sy = starts[k, 1]
        gx = goals[k, 0]
        gy = goals[k, 1]
        if _segment_visible(
            sx, sy, gx, gy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
        ):
            out[k] = math.sqrt((gx - sx) * (gx - sx) + (gy - sy) * (gy - sy))
            continue
        for u in range(w):
            first[u] = np.inf
            ux = nodes[u, 0]
            uy = nodes[u, 1]
            if _segment_visible(
                sx, sy, ux, uy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                first[u] = math.sqrt((ux - sx) * (ux - sx) + (uy - sy) * (uy - sy))
        best = np.inf
        for v in range(w):
            vx = nodes[v, 0]
            vy = nodes[v, 1]
            if not _segment_visible(
                vx, vy, gx, gy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                continue
            last = math.sqrt((gx - vx) * (gx - vx) + (gy - vy) * (gy - vy))
            for u in range(w):
                d = first[u] + node_dist[u, v] + last
                if d < best:
                    best = d
        out[k] = best
    return out


class VisibilityGraphPlanner(PathPlannerBase):
    """Exact shortest paths among the inflated obstacles: the optimum of Section V-A's comparisons.

    Parameters
    ----------
    pmap : a map with ``.obstacles`` (list of (k, 2) arrays) and ``.bounds``.
    robot_radius_m : robot disc radius in metres.

    Attributes
    ----------
    model : the shared :class:`~mrtpp.planning.collision.CollisionModel`.
    nodes : (W, 2) graph nodes in metres: free usable waypoints, one per distinct position.
    node_dist : (W, W) shortest node-to-node lengths in metres, inf where unreachable.
    """

    name = "exact"

    def __init__(self, pmap, robot_radius_m: float = 2.5) -> None:
        self.model = CollisionModel.from_map(pmap, robot_radius_m)
        self.params = {"robot_radius_m": float(robot_radius_m)}
        m = self.model
        distinct = np.unique(m.waypoint_canonical)
        distinct = distinct[m.points_free(m.waypoints[distinct])]
        self.nodes = np.ascontiguousarray(m.waypoints[distinct], dtype=np.float64).reshape(-1, 2)
        edges = self._legs(self.nodes, self.nodes, symmetric=True)
        np.fill_diagonal(edges, np.inf)
        graph = csgraph_from_dense(edges, null_value=np.inf)
        self.node_dist, self._node_pred = shortest_path(
            graph, method="D", directed=False, return_predecessors=True
        )

    def _legs(self, points: np.ndarray, others: np.ndarray, symmetric: bool = False) -> np.ndarray:
        m = self.model
        return leg_lengths_kernel(
            points, others, symmetric,
            m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets,
        )

    def _node_route(self, u: int, v: int) -> list[int]:
        """Node indices of the shortest node path from ``u`` to ``v`` (both included)."""
        route = [v]
        while route[-1] != u:
            route.append(int(self._node_pred[u, route[-1]]))
        return route[::-1]

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """The shortest collision-free path from ``start`` to ``goal``.

        Parameters
        ----------
        start, goal : (x, y) in metres.

        Returns
        -------
        The optimal path (start, nodes, goal); None if start or goal is not free or no path exists.
        """
        s = np.array([[float(start[0]), float(start[1])]])
        g = np.array([[float(goal[0]), float(goal[1])]])
        if not (self.model.point_free(s[0]) and self.model.point_free(g[0])):
            return None
        if self._legs(s, g)[0, 0] < np.inf:
            return Path.from_points(np.vstack([s, g]))
        first = self._legs(s, self.nodes)[0]
        last = self._legs(g, self.nodes)[0]
        total = first[:, None] + self.node_dist + last[None, :]
        u, v = np.unravel_index(int(np.argmin(total)), total.shape)
        if not total[u, v] < np.inf:
            return None
        return Path.from_points(np.vstack([s, self.nodes[self._node_route(int(u), int(v))], g]))

    def node_legs(self, points: np.ndarray) -> np.ndarray:
        """(n, W) straight lengths in metres from ``points`` to the graph nodes; inf where hidden."""
        return self._legs(np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2), self.nodes)

    def length_matrix(
        self, sources: np.ndarray, targets: np.ndarray, target_legs: np.ndarray | None = None
    ) -> np.ndarray:
        """All-pairs shortest path lengths, the batch form used for cost matrices (Section IV-B).

        Parameters
        ----------
        sources : (n, 2) points in metres.
        targets : (m, 2) points in metres.
        target_legs : ``node_legs(targets)`` when the caller already has it (cost matrices built in
            blocks of sources reuse it for every block); the result is the same either way.

        Returns
        -------
        (n, m) float64 lengths in metres; NaN where the source or target is not free or no path
        exists.
        """
        sources = np.ascontiguousarray(sources, dtype=np.float64).reshape(-1, 2)
        targets = np.ascontiguousarray(targets, dtype=np.float64).reshape(-1, 2)
        same = sources.shape == targets.shape and bool(np.array_equal(sources, targets))
        direct = self._legs(sources, targets, symmetric=same)
        first = self._legs(sources, self.nodes)
        if target_legs is not None:
            last = target_legs
        else:
            last = first if same else self._legs(targets, self.nodes)
        lengths = _combine_kernel(direct, _to_nodes_kernel(first, self.node_dist), last)
        lengths[~self.model.points_free(sources), :] = np.inf
        lengths[:, ~self.model.points_free(targets)] = np.inf
        lengths[~(lengths < np.inf)] = np.nan
        return lengths

    def plan_lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Pairwise form: (N,) shortest lengths in metres of ``starts[k] -> goals[k]``; NaN if none.

        Parameters
        ----------
        starts, goals : (N, 2) points in metres.
        """
        starts = np.ascontiguousarray(starts, dtype=np.float64).reshape(-1, 2)
        goals = np.ascontiguousarray(goals, dtype=np.float64).reshape(-1, 2)
        if starts.shape != goals.shape:
            raise ValueError(f"starts {starts.shape} and goals {goals.shape} differ in shape")
        m = self.model
        lengths = pair_lengths_kernel(
            starts, goals, self.nodes, self.node_dist,
            m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets,
        )
        lengths[~(m.points_free(starts) & m.points_free(goals))] = np.inf
        lengths[~(lengths < np.inf)] = np.nan
        return lengths
