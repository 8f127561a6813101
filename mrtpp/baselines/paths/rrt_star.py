"""RRT* (Karaman and Frazzoli 2011) in the free space of the collision polygons: a Fig. 3 baseline.

As in the paper's evaluation (Section V-A), the tree grows only until it first reaches the goal
("RRT* ends the iteration once a collision-free path is found"), and that path then goes through the
shared shortcut smoothing (:func:`~mrtpp.planning.smoothing.shortcut`).

One iteration: sample a point uniformly in the map bounds (the goal itself with probability
``goal_bias``); steer from its nearest tree node by at most ``step_m``; keep the new node when the
closed segment touches no collision polygon (the closed test of the shared collision model; the tree
starts at a free point, so a segment that touches no edge ends at a free point); choose as its parent
the node within the rewiring radius that gives it the shortest path from the start; rewire the other
nodes within that radius through it when that shortens their path, updating the costs of their
subtrees. The rewiring radius is ``min(step_m, gamma * sqrt(log n / n))`` with
``gamma = 2 * sqrt(1.5 * area / pi)``, ``area`` the bounds area (the free area's upper bound, so above
RRT*'s asymptotic-optimality threshold). After each new node, the goal joins the tree when a node
within ``step_m`` of it sees it (the parent giving the shortest path), and the search stops.

Nearest and near nodes come from a bucket grid of ``step_m`` cells (ring search for the nearest).

Randomness: every query seeds numba's generator from ``seed`` and the query's coordinates, so the same
planner settings give the same path for the same start and goal, whatever the order of queries.

Time limit (the paper's 1499.99 ms rule): the numba kernel returns to Python every
:data:`CHUNK_ITERATIONS` iterations; Python reads the clock and gives up (``plan`` returns None) once
``time_limit_ms`` has passed, at most one chunk late (measured: under 4 ms with a 24,000-node tree
trapped in a closed room of the paper's small map). The tree is also capped at ``max_nodes`` nodes and ``max_iterations``
iterations, either of which ends the query as a failure.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
from numba import njit

from mrtpp.maps.geometry import segment_hits_any_edge
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel
from mrtpp.planning.smoothing import shortcut

DEFAULT_TIME_LIMIT_MS = 1499.99
CHUNK_ITERATIONS = 250

RUNNING = 0
FOUND = 1
EXHAUSTED = 2

# state slots
_NODES = 0
_ITERATIONS = 1
_GOAL_NODE = 2


@njit(cache=True)
def _seed(seed: int) -> None:
    np.random.seed(seed)


@njit(cache=True)
def _bucket(x, y, x0, y0, cell_m, nbx, nby):
    bx = min(max(int((x - x0) / cell_m), 0), nbx - 1)
    by = min(max(int((y - y0) / cell_m), 0), nby - 1)
    return bx, by


@njit(cache=True)
def _add_node(x, y, par, cost_m, nodes, parent, cost, first_child, next_sibling,
              bucket_head, bucket_next, state, x0, y0, cell_m, nbx, nby):
    """Append a node with its parent; link it into its parent's children and its bucket."""
    k = state[_NODES]
    state[_NODES] += 1
    nodes[k, 0] = x
    nodes[k, 1] = y
    parent[k] = par
    cost[k] = cost_m
    first_child[k] = -1
    next_sibling[k] = -1
    if par >= 0:
        next_sibling[k] = first_child[par]
        first_child[par] = k
    bx, by = _bucket(x, y, x0, y0, cell_m, nbx, nby)
    b = by * nbx + bx
    bucket_next[k] = bucket_head[b]
    bucket_head[b] = k
    return k


@njit(cache=True)
def _cheapest_parent(x, y, best, best_cost, skip, count, near_buf, nodes, cost, edge_start, edge_end,
                     obstacle_bbox, obstacle_edge_offsets):
    """The near node (other than ``skip``) that reaches ``(x, y)`` cheapest along a free segment.

    Starts from the candidate ``best`` at ``best_cost``; returns the winner and its cost.
    """
    for i in range(count):
        q = near_buf[i]
        if q == skip:
            continue
        qx = nodes[q, 0]
        qy = nodes[q, 1]
        c = cost[q] + math.sqrt((qx - x) * (qx - x) + (qy - y) * (qy - y))
        if c < best_cost and not segment_hits_any_edge(
            qx, qy, x, y, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
        ):
            best = q
            best_cost = c
    return best, best_cost


@njit(cache=True)
def _nearest(x, y, nodes, bucket_head, bucket_next, x0, y0, cell_m, nbx, nby):
    """Index of the tree node nearest to (x, y): bucket rings until no closer node can remain."""
    bx, by = _bucket(x, y, x0, y0, cell_m, nbx, nby)
    best = -1
    best_d2 = np.inf
    ring = 0
    while True:
        for cy in range(by - ring, by + ring + 1):
            if cy < 0 or cy >= nby:
                continue
            on_edge_row = cy == by - ring or cy == by + ring
            step = 1 if on_edge_row else 2 * ring
            cx = bx - ring
            while cx <= bx + ring:
                if 0 <= cx < nbx:
                    k = bucket_head[cy * nbx + cx]
                    while k >= 0:
                        dx = nodes[k, 0] - x
                        dy = nodes[k, 1] - y
                        d2 = dx * dx + dy * dy
                        if d2 < best_d2:
                            best_d2 = d2
                            best = k
                        k = bucket_next[k]
                cx += step
        if best >= 0 and math.sqrt(best_d2) <= ring * cell_m:
            return best
        if ring > nbx + nby:
            return best
        ring += 1


@njit(cache=True)
def _near(x, y, radius_m, nodes, bucket_head, bucket_next, x0, y0, cell_m, nbx, nby, out):
    """Tree nodes within ``radius_m`` (<= one bucket) of (x, y) into ``out``; returns their count."""
    bx, by = _bucket(x, y, x0, y0, cell_m, nbx, nby)
    r2 = radius_m * radius_m
    n = 0
    for cy in range(max(by - 1, 0), min(by + 2, nby)):
        for cx in range(max(bx - 1, 0), min(bx + 2, nbx)):
            k = bucket_head[cy * nbx + cx]
            while k >= 0:
                dx = nodes[k, 0] - x
                dy = nodes[k, 1] - y
                if dx * dx + dy * dy <= r2 and n < out.shape[0]:
                    out[n] = k
                    n += 1
                k = bucket_next[k]
    return n


@njit(cache=True)
def _reparent(q, new_parent, new_cost, parent, cost, first_child, next_sibling, stack):
    """Move node ``q`` under ``new_parent`` at ``new_cost``; shift its whole subtree's costs alike."""
    old = parent[q]
    if first_child[old] == q:
        first_child[old] = next_sibling[q]
    else:
        k = first_child[old]
        while next_sibling[k] != q:
            k = next_sibling[k]
        next_sibling[k] = next_sibling[q]
    parent[q] = new_parent
    next_sibling[q] = first_child[new_parent]
    first_child[new_parent] = q
    delta = new_cost - cost[q]
    top = 0
    stack[top] = q
    top += 1
    while top > 0:
        top -= 1
        k = stack[top]
        cost[k] += delta
        c = first_child[k]
        while c >= 0:
            stack[top] = c
            top += 1
            c = next_sibling[c]


@njit(cache=True)
def rrt_star_step(
    iterations, gx, gy, step_m, goal_bias, gamma, max_iterations, bounds,
    nodes, parent, cost, first_child, next_sibling, bucket_head, bucket_next, near_buf, stack,
    state, cell_m, nbx, nby, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
):
    """Grow the tree for up to ``iterations`` iterations; RUNNING, FOUND (goal node in state) or EXHAUSTED."""
    x0 = bounds[0]
    y0 = bounds[1]
    capacity = nodes.shape[0]
    for _ in range(iterations):
        if state[_ITERATIONS] >= max_iterations or state[_NODES] >= capacity - 1:
            return EXHAUSTED
        state[_ITERATIONS] += 1
        if np.random.random() < goal_bias:
            sx = gx
            sy = gy
        else:
            sx = bounds[0] + np.random.random() * (bounds[2] - bounds[0])
            sy = bounds[1] + np.random.random() * (bounds[3] - bounds[1])
        nearest = _nearest(sx, sy, nodes, bucket_head, bucket_next, x0, y0, cell_m, nbx, nby)
        ax = nodes[nearest, 0]
        ay = nodes[nearest, 1]
        d = math.sqrt((sx - ax) * (sx - ax) + (sy - ay) * (sy - ay))
        if d == 0.0:
            continue
        scale = min(1.0, step_m / d)
        nx_ = ax + (sx - ax) * scale
        ny_ = ay + (sy - ay) * scale
        if segment_hits_any_edge(ax, ay, nx_, ny_, edge_start, edge_end, obstacle_bbox,
                                 obstacle_edge_offsets):
            continue
        n = state[_NODES]
        radius = min(step_m, gamma * math.sqrt(math.log(n + 1.0) / (n + 1.0)))
        count = _near(nx_, ny_, radius, nodes, bucket_head, bucket_next, x0, y0, cell_m, nbx, nby,
                      near_buf)
        best, best_cost = _cheapest_parent(nx_, ny_, nearest, cost[nearest] + d * scale, nearest, count,
                                           near_buf, nodes, cost, edge_start, edge_end, obstacle_bbox,
                                           obstacle_edge_offsets)
        k = _add_node(nx_, ny_, best, best_cost, nodes, parent, cost, first_child, next_sibling,
                      bucket_head, bucket_next, state, x0, y0, cell_m, nbx, nby)
        for i in range(count):
            q = near_buf[i]
            if q == best:
                continue
            qx = nodes[q, 0]
            qy = nodes[q, 1]
            c = best_cost + math.sqrt((qx - nx_) * (qx - nx_) + (qy - ny_) * (qy - ny_))
            if c < cost[q] and not segment_hits_any_edge(
                nx_, ny_, qx, qy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                _reparent(q, k, c, parent, cost, first_child, next_sibling, stack)
        dg = math.sqrt((gx - nx_) * (gx - nx_) + (gy - ny_) * (gy - ny_))
        if dg > step_m:
            continue
        count = _near(gx, gy, step_m, nodes, bucket_head, bucket_next, x0, y0, cell_m, nbx, nby,
                      near_buf)
        best, best_cost = _cheapest_parent(gx, gy, -1, np.inf, -1, count, near_buf, nodes, cost, edge_start,
                                           edge_end, obstacle_bbox, obstacle_edge_offsets)
        if best >= 0:
            state[_GOAL_NODE] = _add_node(
                gx, gy, best, best_cost, nodes, parent, cost, first_child, next_sibling,
                bucket_head, bucket_next, state, x0, y0, cell_m, nbx, nby,
            )
            return FOUND
    return RUNNING


class RRTStarPlanner(PathPlannerBase):
    """RRT* stopped at its first solution, then the shared smoothing (registry ``rrtstar``).

    Parameters
    ----------
    pmap : a map with ``.obstacles`` and ``.bounds``.
    robot_radius_m : robot disc radius in metres.
    step_m : steering step and largest rewiring radius in metres; default 1/32 of the longer side of
        the bounds.
    goal_bias : probability of sampling the goal itself.
    seed : base seed of the per-query random streams.
    time_limit_ms : per-query limit in milliseconds; a query past it returns None.
    max_nodes : tree capacity per query.
    max_iterations : sampling iterations per query.
    """

    name = "rrtstar"
    time_limited = True  # takes ``time_limit_ms``

    def __init__(
        self, pmap, robot_radius_m: float = 2.5, step_m: float | None = None,
        goal_bias: float = 0.05, seed: int = 0, time_limit_ms: float = DEFAULT_TIME_LIMIT_MS,
        max_nodes: int = 200_000, max_iterations: int = 2_000_000,
    ) -> None:
        self.model = CollisionModel.from_map(pmap, robot_radius_m)
        xmin, ymin, xmax, ymax = self.model.bounds
        if step_m is None:
            step_m = max(xmax - xmin, ymax - ymin) / 32.0
        if not step_m > 0.0:
            raise ValueError(f"step_m must be positive, got {step_m}")
        if not 0.0 <= goal_bias < 1.0:
            raise ValueError(f"goal_bias must be in [0, 1), got {goal_bias}")
        if not time_limit_ms > 0.0:
            raise ValueError(f"time_limit_ms must be positive, got {time_limit_ms}")
        if max_nodes < 2 or max_iterations < 1:
            raise ValueError("max_nodes must be at least 2 and max_iterations at least 1")
        self.step_m = float(step_m)
        self.goal_bias = float(goal_bias)
        self.seed = int(seed)
        self.time_limit_ms = float(time_limit_ms)
        self.max_iterations = int(max_iterations)
        self.params = {"robot_radius_m": float(robot_radius_m), "step_m": self.step_m,
                       "goal_bias": self.goal_bias, "seed": self.seed,
                       "time_limit_ms": self.time_limit_ms, "max_nodes": int(max_nodes),
                       "max_iterations": self.max_iterations}
        self._bounds = np.array(self.model.bounds, dtype=np.float64)
        self._gamma = 2.0 * math.sqrt(1.5 * (xmax - xmin) * (ymax - ymin) / math.pi)
        self._nbx = max(1, math.ceil((xmax - xmin) / self.step_m))
        self._nby = max(1, math.ceil((ymax - ymin) / self.step_m))
        self._nodes = np.zeros((max_nodes, 2))
        self._parent = np.zeros(max_nodes, dtype=np.int64)
        self._cost = np.zeros(max_nodes)
        self._first_child = np.zeros(max_nodes, dtype=np.int64)
        self._next_sibling = np.zeros(max_nodes, dtype=np.int64)
        self._bucket_next = np.zeros(max_nodes, dtype=np.int64)
        self._bucket_head = np.full(self._nbx * self._nby, -1, dtype=np.int64)
        self._near = np.zeros(max_nodes, dtype=np.int64)
        self._stack = np.zeros(max_nodes, dtype=np.int64)
        self._state = np.zeros(3, dtype=np.int64)
        self._root(xmin, ymin)  # compile the kernels now, so that no query's clock pays for it
        self._grow(0, xmin, ymin)

    def _root(self, sx: float, sy: float) -> None:
        """Empty the tree and plant its root at the start."""
        self._bucket_head[:] = -1
        self._state[:] = 0
        _add_node(sx, sy, -1, 0.0, self._nodes, self._parent, self._cost, self._first_child,
                  self._next_sibling, self._bucket_head, self._bucket_next, self._state,
                  self._bounds[0], self._bounds[1], self.step_m, self._nbx, self._nby)

    def _grow(self, iterations: int, gx: float, gy: float) -> int:
        """Up to ``iterations`` sampling iterations towards the goal ``(gx, gy)``; the kernel's status."""
        m = self.model
        return rrt_star_step(
            iterations, gx, gy, self.step_m, self.goal_bias, self._gamma,
            self.max_iterations, self._bounds, self._nodes, self._parent, self._cost,
            self._first_child, self._next_sibling, self._bucket_head, self._bucket_next,
            self._near, self._stack, self._state, self.step_m, self._nbx, self._nby,
            m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets,
        )

    @property
    def last_iterations(self) -> int:
        """Sampling iterations the last query used."""
        return int(self._state[_ITERATIONS])

    def _query_seed(self, sx: float, sy: float, gx: float, gy: float) -> int:
        words = np.frombuffer(np.array([sx, sy, gx, gy]).tobytes(), dtype=np.uint32)
        return int(np.random.SeedSequence([self.seed, *words.tolist()]).generate_state(1)[0])

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """Grow a tree from ``start`` until it reaches ``goal``; None when not free, capped or timed out.

        Parameters
        ----------
        start, goal : (x, y) in metres.

        Returns
        -------
        The shortcut-smoothed first solution, or None.
        """
        deadline = time.perf_counter() + self.time_limit_ms / 1000.0
        sx, sy, gx, gy = float(start[0]), float(start[1]), float(goal[0]), float(goal[1])
        m = self.model
        if not (m.point_free((sx, sy)) and m.point_free((gx, gy))):
            return None
        _seed(self._query_seed(sx, sy, gx, gy))
        self._root(sx, sy)
        while True:
            status = self._grow(CHUNK_ITERATIONS, gx, gy)
            if status == FOUND:
                break
            if status == EXHAUSTED or time.perf_counter() > deadline:
                return None
        chain = [int(self._state[_GOAL_NODE])]
        while self._parent[chain[-1]] >= 0:
            chain.append(int(self._parent[chain[-1]]))
        return Path.from_points(shortcut(self._nodes[chain[::-1]], m))
