"""The obstacle-vertex search (OVS) path planner: paper Section IV-A, Algorithm 1.

From the current node ``p`` towards the current target ``t`` (first the goal), the obstacles whose
collision polygon the segment ``p -> t`` hits each propose one convex waypoint vertex (eq. 4-6); the
proposal farthest from the line ``p -> t`` wins (eq. 7). A winner visible from ``p`` becomes the next
path node; a hidden one becomes a sub-goal ``t`` and the search repeats without moving (Algorithm 1,
lines 8-14). The path is then shortcut-smoothed.

This module reproduces the authors' released implementation (docs/reference-mode.md, 'OVS: search',
step by step). Where that code differs from or adds to the paper's text:

- Obstacles are inflated by ``c = r + 2e`` (``e = min(r / 5, 1.2)``), not by ``r``; candidates are the
  convex corners of that inflation pushed ``e`` further along their bisectors, inside the bounds.
- Eq. (4) asks a candidate's segment from ``p`` to miss every obstacle; the code only asks it to miss
  the proposing obstacle's own polygon, to be more than ``e / 2`` from ``p`` and not yet on the path,
  and prefers, per side of ``p -> t``, vertices "ahead" (``(v - p) . (t - v) > 0``). Missing every
  obstacle only ranks the proposals afterwards: clear ones first; a blocked winner is the sub-goal.
- Distances are to the infinite line through ``p`` and ``t``, not to the segment; collinear vertices
  belong to neither side. Per side the *farthest* admissible vertex is the side vertex (eq. 5-6).
- Eq. (5) keeps side vertices whose segment to ``t`` misses the proposing obstacle only. When neither
  survives, eq. (6) compares each side's largest distance over all its convex vertices instead of the
  vertices' own, and that value is also what eq. (7) compares.
- Ties go to the first candidate met: left before right, obstacles and vertices in map order.
- A node is never used twice. A failed search is rerun from goal to start and the result reversed.
- The released code has no iteration cap and can circle sub-goals forever (e.g. out of an enclosed
  pocket); here a search fails cleanly after ``max_iterations`` steps.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numba import njit

from mrtpp.maps.geometry import segment_hits_any_edge, segment_hits_obstacle
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel
from mrtpp.planning.smoothing import shortcut_kernel

DEFAULT_MAX_ITERATIONS = 2000


@njit(cache=True)
def _obstacle_candidate(
    px, py, tx, ty, o, min_step_m, used,
    edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
    waypoints, waypoint_offsets, waypoint_canonical,
):
    """Obstacle ``o``'s proposal for the step ``p -> t`` (eq. 4-6 as released): (index or -1, d)."""
    dx = tx - px
    dy = ty - py
    length = math.sqrt(dx * dx + dy * dy)
    dmax_left = 0.0
    dmax_right = 0.0
    left_ahead = -1
    left_behind = -1
    right_ahead = -1
    right_behind = -1
    d_left_ahead = 0.0
    d_left_behind = 0.0
    d_right_ahead = 0.0
    d_right_behind = 0.0
    for v in range(waypoint_offsets[o], waypoint_offsets[o + 1]):
        vx = waypoints[v, 0]
        vy = waypoints[v, 1]
        side = (px - vx) * dy - (py - vy) * dx
        if side == 0.0:
            continue
        d = abs(side) / length
        left = side > 0.0
        if left:
            if d > dmax_left:
                dmax_left = d
        elif d > dmax_right:
            dmax_right = d
        if used[waypoint_canonical[v]]:
            continue
        ex = vx - px
        ey = vy - py
        if not math.sqrt(ex * ex + ey * ey) > min_step_m:
            continue
        ahead = ex * (tx - vx) + ey * (ty - vy) > 0.0
        if left:
            best = left_ahead if ahead else left_behind
            best_d = d_left_ahead if ahead else d_left_behind
        else:
            best = right_ahead if ahead else right_behind
            best_d = d_right_ahead if ahead else d_right_behind
        if best >= 0 and not d > best_d:
            continue
        if segment_hits_obstacle(
            px, py, vx, vy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, o
        ):
            continue
        if left and ahead:
            left_ahead = v
            d_left_ahead = d
        elif left:
            left_behind = v
            d_left_behind = d
        elif ahead:
            right_ahead = v
            d_right_ahead = d
        else:
            right_behind = v
            d_right_behind = d
    left_v, d_left = (left_ahead, d_left_ahead) if left_ahead >= 0 else (left_behind, d_left_behind)
    right_v, d_right = (
        (right_ahead, d_right_ahead) if right_ahead >= 0 else (right_behind, d_right_behind)
    )
    if left_v >= 0 and right_v >= 0:
        left_ok = not segment_hits_obstacle(
            waypoints[left_v, 0], waypoints[left_v, 1], tx, ty,
            edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, o,
        )
        right_ok = not segment_hits_obstacle(
            waypoints[right_v, 0], waypoints[right_v, 1], tx, ty,
            edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, o,
        )
        if left_ok and right_ok:
            return (left_v, d_left) if d_left <= d_right else (right_v, d_right)
        if left_ok:
            return left_v, d_left
        if right_ok:
            return right_v, d_right
        return (left_v, dmax_left) if dmax_left <= dmax_right else (right_v, dmax_right)
    if left_v >= 0:
        return left_v, d_left
    return right_v, d_right


@njit(cache=True)
def _mark_used(x, y, used, waypoints, waypoint_canonical):
    """Mark every waypoint at exactly (x, y) as a used path node."""
    for v in range(waypoints.shape[0]):
        if waypoints[v, 0] == x and waypoints[v, 1] == y:
            used[waypoint_canonical[v]] = True


@njit(cache=True)
def ovs_search(
    sx, sy, gx, gy, min_step_m, max_iterations,
    edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
    waypoints, waypoint_offsets, waypoint_canonical, path,
):
    """One OVS search from s to g (Algorithm 1 as released), raw nodes into ``path``.

    ``path`` needs ``len(waypoints) + 2`` rows. Returns the number of nodes written on success, 0 when
    no obstacle offers a candidate, -1 when ``max_iterations`` steps pass without reaching the goal.
    """
    n_obstacles = obstacle_bbox.shape[0]
    used = np.zeros(waypoints.shape[0], dtype=np.bool_)
    _mark_used(sx, sy, used, waypoints, waypoint_canonical)
    path[0, 0] = sx
    path[0, 1] = sy
    count = 1
    px, py = sx, sy
    tx, ty = gx, gy
    target = -1
    for _ in range(max_iterations):
        blocked_any = False
        clear_v = -1
        clear_d = 0.0
        blocked_v = -1
        blocked_d = 0.0
        for o in range(n_obstacles):
            if not segment_hits_obstacle(
                px, py, tx, ty, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, o
            ):
                continue
            blocked_any = True
            v, d = _obstacle_candidate(
                px, py, tx, ty, o, min_step_m, used,
                edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
                waypoints, waypoint_offsets, waypoint_canonical,
            )
            if v < 0:
                continue
            if not segment_hits_any_edge(
                px, py, waypoints[v, 0], waypoints[v, 1],
                edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
            ):
                if clear_v < 0 or d > clear_d:
                    clear_v = v
                    clear_d = d
            elif blocked_v < 0 or d > blocked_d:
                blocked_v = v
                blocked_d = d
        if not blocked_any:
            step = target
        elif clear_v >= 0:
            step = clear_v
        elif blocked_v >= 0:
            target = blocked_v
            tx = waypoints[blocked_v, 0]
            ty = waypoints[blocked_v, 1]
            continue
        else:
            return 0
        if step < 0:
            path[count, 0] = gx
            path[count, 1] = gy
            return count + 1
        px = waypoints[step, 0]
        py = waypoints[step, 1]
        path[count, 0] = px
        path[count, 1] = py
        count += 1
        _mark_used(px, py, used, waypoints, waypoint_canonical)
        tx, ty = gx, gy
        target = -1
    return -1


@njit(cache=True)
def ovs_plan_kernel(
    sx, sy, gx, gy, min_step_m, max_iterations,
    edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
    waypoints, waypoint_offsets, waypoint_canonical, out,
):
    """Full OVS query: search, reverse retry on failure, shortcut; smoothed nodes into ``out``.

    ``out`` needs ``len(waypoints) + 2`` rows; returns the number of rows written (0 on failure).
    Start and goal must already be known to be free.
    """
    raw = np.empty((waypoints.shape[0] + 2, 2))
    count = ovs_search(
        sx, sy, gx, gy, min_step_m, max_iterations,
        edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
        waypoints, waypoint_offsets, waypoint_canonical, raw,
    )
    if count > 0:
        return shortcut_kernel(
            raw, count, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, out
        )
    count = ovs_search(
        gx, gy, sx, sy, min_step_m, max_iterations,
        edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
        waypoints, waypoint_offsets, waypoint_canonical, raw,
    )
    if count <= 0:
        return 0
    smoothed = np.empty_like(raw)
    written = shortcut_kernel(
        raw, count, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets, smoothed
    )
    for i in range(written):
        out[i, 0] = smoothed[written - 1 - i, 0]
        out[i, 1] = smoothed[written - 1 - i, 1]
    return written


@njit(cache=True)
def ovs_lengths_kernel(
    starts, goals, starts_free, goals_free, min_step_m, max_iterations,
    edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
    waypoints, waypoint_offsets, waypoint_canonical,
):
    """Path lengths in metres for every pair ``starts[i] -> goals[i]``; NaN where OVS fails."""
    n = starts.shape[0]
    lengths = np.empty(n)
    out = np.empty((waypoints.shape[0] + 2, 2))
    for i in range(n):
        if not (starts_free[i] and goals_free[i]):
            lengths[i] = np.nan
            continue
        written = ovs_plan_kernel(
            starts[i, 0], starts[i, 1], goals[i, 0], goals[i, 1], min_step_m, max_iterations,
            edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
            waypoints, waypoint_offsets, waypoint_canonical, out,
        )
        if written == 0:
            lengths[i] = np.nan
            continue
        total = 0.0
        for k in range(written - 1):
            ex = out[k + 1, 0] - out[k, 0]
            ey = out[k + 1, 1] - out[k, 1]
            total += math.sqrt(ex * ex + ey * ey)
        lengths[i] = total
    return lengths


class OVSPlanner(PathPlannerBase):
    """The paper's OVS planner (Section IV-A, Algorithm 1), as the authors' code behaves.

    Parameters
    ----------
    pmap : a map with ``.obstacles`` (list of (k, 2) arrays) and ``.bounds``.
    robot_radius_m : robot disc radius in metres.
    max_iterations : cap on search steps per direction; reaching it counts as a failure.
    """

    name = "ovs"

    def __init__(
        self, pmap, robot_radius_m: float = 2.5, max_iterations: int = DEFAULT_MAX_ITERATIONS
    ) -> None:
        if max_iterations < 1:
            raise ValueError(f"max_iterations must be at least 1, got {max_iterations}")
        self.model = CollisionModel.from_map(pmap, robot_radius_m)
        self.max_iterations = int(max_iterations)
        self.params = {"robot_radius_m": float(robot_radius_m), "max_iterations": self.max_iterations}
        self._min_step_m = 0.5 * self.model.margin_m
        self._out = np.empty((len(self.model.waypoints) + 2, 2))

    def _arrays(self) -> tuple:
        m = self.model
        return (
            m.edge_start, m.edge_end, m.obstacle_bbox, m.obstacle_edge_offsets,
            m.waypoints, m.waypoint_offsets, m.waypoint_canonical,
        )

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """Plan one path; None when start or goal is not free or the search fails both ways.

        Parameters
        ----------
        start, goal : (x, y) in metres.

        Returns
        -------
        The shortcut-smoothed path, or None.
        """
        if not (self.model.point_free(start) and self.model.point_free(goal)):
            return None
        written = ovs_plan_kernel(
            float(start[0]), float(start[1]), float(goal[0]), float(goal[1]),
            self._min_step_m, self.max_iterations, *self._arrays(), self._out,
        )
        if written == 0:
            return None
        return Path.from_points(self._out[:written].copy())

    def plan_lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Batch form for cost matrices: (N,) path lengths in metres, NaN where planning fails.

        Parameters
        ----------
        starts, goals : (N, 2) arrays of points in metres.
        """
        starts = np.ascontiguousarray(starts, dtype=np.float64).reshape(-1, 2)
        goals = np.ascontiguousarray(goals, dtype=np.float64).reshape(-1, 2)
        if starts.shape != goals.shape:
            raise ValueError(f"starts {starts.shape} and goals {goals.shape} differ in shape")
        return ovs_lengths_kernel(
            starts, goals, self.model.points_free(starts), self.model.points_free(goals),
            self._min_step_m, self.max_iterations, *self._arrays(),
        )
