"""A* on an 8-connected occupancy grid (Hart, Nilsson, Raphael 1968): a Fig. 3 baseline (Section V-A).

The grid, the start/goal rule, the time limit and the smoothing are those of :mod:`mrtpp.baselines.paths.grid`.
The search is textbook A* with the octile heuristic (admissible and consistent on this grid, so a cell
is expanded at most once and never reopened), an indexed binary heap with decrease-key, and ties in
``f`` broken towards the smaller heuristic (the deeper cell). Its raw path is every cell from the
start's cell to the goal's; the shared shortcut smoothing then removes the redundant ones.

Complexity: ``O(N log N)`` for ``N`` expanded cells, at most every free cell of the grid.
"""

from __future__ import annotations

from numba import njit

from mrtpp.baselines.paths.grid import (
    DCOL,
    DROW,
    EXHAUSTED,
    FOUND,
    RUNNING,
    SQRT2,
    GridPlanner,
    GridSearch,
    heap_pop,
    relax,
)


@njit(cache=True)
def astar_step(budget, free, nx, ny, state, g, parent, seen, closed, heap, heap_f, heap_h, pos):
    """Expand cells until ``budget`` neighbour cells were examined (8 per expansion, counted in ``state[5]``).

    Returns RUNNING, FOUND (goal popped) or EXHAUSTED (queue empty).
    """
    stamp = state[0]
    goal = state[3]
    examined = 0
    while state[1] > 0:
        if examined >= budget:
            return RUNNING
        cur = heap_pop(state, heap, heap_f, heap_h, pos)
        if cur == goal:
            return FOUND
        closed[cur] = stamp
        examined += 8
        state[4] += 8
        state[5] += 1
        row = cur // nx
        col = cur % nx
        g_cur = g[cur]
        for k in range(8):
            r = row + DROW[k]
            c = col + DCOL[k]
            if r < 0 or r >= ny or c < 0 or c >= nx:
                continue
            nb = r * nx + c
            if not free[nb] or closed[nb] == stamp:
                continue
            if k >= 4:
                if not (free[row * nx + c] and free[r * nx + col]):
                    continue
                step = SQRT2
            else:
                step = 1.0
            relax(nb, cur, g_cur + step, goal, nx, stamp, state, g, parent, seen, heap, heap_f, heap_h, pos)
    return EXHAUSTED


class AStarSearch(GridSearch):
    """Resumable A* over a flat free-cell array (see :class:`~mrtpp.baselines.paths.grid.GridSearch`)."""

    def _step(self, budget: int) -> int:
        return int(astar_step(budget, self.free, self.nx, self.ny, self.state, self.g, self.parent,
                              self.seen, self.closed, self.heap, self.heap_f, self.heap_h, self.pos))


class AStarPlanner(GridPlanner):
    """A* on the grid of the collision polygons, then the shared smoothing (registry ``astar``).

    Parameters
    ----------
    pmap : a map with ``.obstacles`` and ``.bounds``.
    robot_radius_m : robot disc radius in metres.
    resolution_m : grid cell side in metres (the paper: 0.25 small, 0.5 medium, 5 large).
    time_limit_ms : per-query limit in milliseconds; a query past it returns None.
    """

    name = "astar"
    search_class = AStarSearch
