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
    waypoints from the same list, and each of its segments passed the same closed test
    (:func:`mrtpp.maps.geometry.segment_hits_any_edge`) in the direction OVS happened to search. Here two
    points are joined when that test finds the segment free in *at least one* direction (rounding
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
    min-plus work, ``k`` being the number of nodes a point sees; ``n m / 2`` segment tests when the
    sources are the targets (one test per unordered pair serves both directions). ``plan`` is the
    same with ``n = m = 1`` plus the walk along Dijkstra's predecessors.

How ``length_matrix`` runs on several cores
    In two passes over ranges of source rows, each range one call of a numba kernel that releases
    the GIL, spread over ``threads`` Python threads: first every straight leg (source to target, the
    triangle ``j >= i`` cut into ranges of equal work when the sources are the targets; source and
    target to every node), then, once they are all done, the min-plus step, which takes
    :data:`SOURCES_PER_SWEEP` sources at a time through every target's visible nodes (listed once
    per call) and writes the lengths over the straight legs in place, so the call holds one
    ``n`` by ``m`` array. Each entry comes from the same floating-point operations in the same
    order whatever the ranges, so the lengths are the same to the bit for every thread count and
    every cut of the sources into blocks. Plain threads rather than numba's ``parallel=True``:
    under the GNU OpenMP layer a process forked after a parallel region (a solver child, an OVS
    worker) aborts when it starts one itself, and the workqueue layer cannot serve two calling
    threads at once (Dask workers).

    The segment test calls :func:`~mrtpp.maps.geometry.segment_hits_edge_range` with the polygons'
    bounding-box rejection written into its loop (:func:`_segment_hits`): the same answers as
    :func:`~mrtpp.maps.geometry.segment_hits_any_edge`, about ten times faster. With that and the
    min-plus step above, the T5000R500 matrices of the large map (5,500 points, 216 nodes, 30 M
    ordered pairs) take about 4 s of CPU time (30 to 40 s through the shared kernel with a min-plus
    step that walks the sources target by target); wall times on two cores are in :mod:`mrtpp.sources.costs`.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from typing import Sequence

import numpy as np
from numba import njit
from scipy.sparse.csgraph import csgraph_from_dense, shortest_path

from mrtpp.maps.geometry import segment_hits_edge_range
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel

SOURCES_PER_SWEEP = 8
"""Sources whose distances to every node one pass over the targets' visible nodes serves at once."""
CHUNKS_PER_THREAD = 16
"""Row ranges per thread in a threaded :meth:`VisibilityGraphPlanner.length_matrix` (for load balance)."""


@njit(cache=True, nogil=True)
def _segment_hits(px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets):
    """:func:`mrtpp.maps.geometry.segment_hits_any_edge`, answer for answer, with its box test in the loop.

    The same comparisons reject a polygon by its bounding box and the same
    :func:`~mrtpp.maps.geometry.segment_hits_edge_range` tests the edges of every other polygon, so each
    segment gets the same answer; going through :func:`~mrtpp.maps.geometry.segment_hits_obstacle` once
    per polygon, as the shared kernel does, makes the test about ten times slower.
    """
    for o in range(obstacle_bbox.shape[0]):
        if max(px, qx) < obstacle_bbox[o, 0] or min(px, qx) > obstacle_bbox[o, 2]:
            continue
        if max(py, qy) < obstacle_bbox[o, 1] or min(py, qy) > obstacle_bbox[o, 3]:
            continue
        if segment_hits_edge_range(
            px, py, qx, qy, edge_start, edge_end, obstacle_edge_offsets[o], obstacle_edge_offsets[o + 1]
        ):
            return True
    return False


@njit(cache=True, nogil=True)
def _segment_visible(px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets):
    """True when the shared closed test finds p-q free in at least one of its two directions."""
    if not _segment_hits(px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets):
        return True
    return not _segment_hits(qx, qy, px, py, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets)


@njit(cache=True, nogil=True)
def _leg_rows(
    points, others, symmetric, out, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, a, b
):
    """Rows ``a..b-1`` of :func:`leg_lengths_kernel` into ``out``.

    With ``symmetric`` row ``i`` tests ``j >= i`` only and writes both ``out[i, j]`` and ``out[j, i]``,
    so ranges of rows run at the same time never write the same entry.
    """
    m = others.shape[0]
    for i in range(a, b):
        px = points[i, 0]
        py = points[i, 1]
        for j in range(i if symmetric else 0, m):
            qx = others[j, 0]
            qy = others[j, 1]
            d = np.inf
            if _segment_visible(
                px, py, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                d = math.sqrt((qx - px) * (qx - px) + (qy - py) * (qy - py))
            out[i, j] = d
            if symmetric:
                out[j, i] = d


@njit(cache=True, nogil=True)
def leg_lengths_kernel(
    points, others, symmetric, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
):
    """(n, m) straight lengths in metres of the segments ``points[i] - others[j]``; inf if hidden.

    With ``symmetric`` (``points`` and ``others`` are the same array) only ``j >= i`` is tested.
    """
    out = np.empty((points.shape[0], others.shape[0]))
    _leg_rows(
        points, others, symmetric, out, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
        0, points.shape[0],
    )
    return out


@njit(cache=True, nogil=True)
def _combine_rows(
    lengths, first_leg, node_dist, seen_start, seen_node, seen_leg, source_free, target_free, a, b
):
    """Rows ``a..b-1`` of the length matrix, in place over the straight lengths in ``lengths``.

    Row ``i``: NaN where the source or the target is not free; the straight length where it is
    finite; else the minimum over the target's visible nodes ``v`` (``seen_node[seen_start[j]:
    seen_start[j + 1]]``, at ``seen_leg`` metres) of ``to_node[v] + seen_leg``, with ``to_node[v]``
    the minimum over the source's visible nodes ``u`` of ``first_leg[i, u] + node_dist[u, v]``; NaN
    where that is inf. :data:`SOURCES_PER_SWEEP` sources share one pass over the targets.
    """
    w = node_dist.shape[0]
    m = lengths.shape[1]
    to_node = np.empty((SOURCES_PER_SWEEP, w))
    for i0 in range(a, b, SOURCES_PER_SWEEP):
        rows = min(SOURCES_PER_SWEEP, b - i0)
        for r in range(rows):
            to_node[r, :] = np.inf
            for u in range(w):
                leg = first_leg[i0 + r, u]
                if not leg < np.inf:
                    continue
                for v in range(w):
                    d = leg + node_dist[u, v]
                    if d < to_node[r, v]:
                        to_node[r, v] = d
        for j in range(m):
            lo = seen_start[j]
            hi = seen_start[j + 1]
            for r in range(rows):
                i = i0 + r
                if not (source_free[i] and target_free[j]):
                    lengths[i, j] = np.nan
                    continue
                if lengths[i, j] < np.inf:
                    continue
                best = np.inf
                for k in range(lo, hi):
                    d = to_node[r, seen_node[k]] + seen_leg[k]
                    if d < best:
                        best = d
                lengths[i, j] = best if best < np.inf else np.nan


@njit(cache=True, nogil=True)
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


def _row_ranges(n_rows: int, n_cols: int, triangle: bool, threads: int) -> list[tuple[int, int]]:
    """Consecutive ranges ``[a, b)`` covering ``n_rows`` rows, each of about equal work.

    One range for one thread, else :data:`CHUNKS_PER_THREAD` per thread; row ``i`` of a ``triangle``
    holds ``n_cols - i`` entries, any other row ``n_cols``.
    """
    count = min(n_rows, CHUNKS_PER_THREAD * threads) if threads > 1 else min(n_rows, 1)
    if count == 0:
        return []
    work = np.cumsum(n_cols - np.arange(n_rows) if triangle else np.ones(n_rows))
    cuts = np.searchsorted(work, work[-1] * np.arange(1, count) / count) + 1
    bounds = np.unique(np.r_[0, np.minimum(cuts, n_rows), n_rows])
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _run(pool: ThreadPoolExecutor | None, calls: list) -> None:
    """Every ``(kernel, args)`` of ``calls``: on the pool's threads (waiting for all), or here."""
    if pool is None:
        for kernel, args in calls:
            kernel(*args)
        return
    for future in [pool.submit(kernel, *args) for kernel, args in calls]:
        future.result()


def _visible_nodes(legs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each row's visible nodes of an (m, W) leg matrix, compressed: starts (m + 1,), nodes, legs in metres."""
    seen = legs < np.inf
    starts = np.zeros(len(legs) + 1, dtype=np.int64)
    np.cumsum(seen.sum(axis=1), out=starts[1:])
    return starts, np.nonzero(seen)[1].astype(np.int64), np.ascontiguousarray(legs[seen])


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
        self,
        sources: np.ndarray,
        targets: np.ndarray,
        target_legs: np.ndarray | None = None,
        threads: int = 1,
    ) -> np.ndarray:
        """All-pairs shortest path lengths, the batch form used for cost matrices (Section IV-B).

        Parameters
        ----------
        sources : (n, 2) points in metres.
        targets : (m, 2) points in metres.
        target_legs : ``node_legs(targets)`` when the caller already has it (cost matrices built in
            blocks of sources reuse it for every block); the result is the same either way.
        threads : threads to run the kernels on, each on its own ranges of rows; the result is the
            same to the bit for every count.

        Returns
        -------
        (n, m) float64 lengths in metres; NaN where the source or target is not free or no path
        exists.
        """
        sources = np.ascontiguousarray(sources, dtype=np.float64).reshape(-1, 2)
        targets = np.ascontiguousarray(targets, dtype=np.float64).reshape(-1, 2)
        same = sources.shape == targets.shape and bool(np.array_equal(sources, targets))
        m, n, w = self.model, len(sources), len(self.nodes)
        geometry = (m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets)
        lengths = np.empty((n, len(targets)))
        first = np.empty((n, w))
        legs = [(sources, self.nodes, False, first), (sources, targets, same, lengths)]
        last = first if same else target_legs
        if last is None:
            last = np.empty((len(targets), w))
            legs.append((targets, self.nodes, False, last))
        threads = max(1, int(threads))
        with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as pool:
            _run(pool, [(_leg_rows, (points, others, symmetric, out, *geometry, a, b))
                        for points, others, symmetric, out in legs
                        for a, b in _row_ranges(len(points), len(others), symmetric, threads)])
            seen = _visible_nodes(np.asarray(last, dtype=np.float64))
            free = (m.points_free(sources), m.points_free(targets))
            _run(pool, [(_combine_rows, (lengths, first, self.node_dist, *seen, *free, a, b))
                        for a, b in _row_ranges(n, len(targets), False, threads)])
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
