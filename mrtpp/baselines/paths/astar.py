"""A* on an 8-connected occupancy grid (Hart, Nilsson, Raphael 1968): a Fig. 3 baseline (Section V-A).

The grid, the start/goal rule and the smoothing are those of :mod:`mrtpp.baselines.paths.grid`, the
open list, the loop and the time limit those of :mod:`mrtpp.baselines.paths.grid_search`.
The search is textbook A* with the octile heuristic (admissible and consistent on this grid, so a cell
is expanded at most once and never reopened), an indexed binary heap with decrease-key, and ties in
``f`` broken towards the smaller heuristic (the deeper cell). Its raw path is every cell from the
start's cell to the goal's; the shared shortcut smoothing then removes the redundant ones.

Complexity: ``O(N log N)`` for ``N`` expanded cells, at most every free cell of the grid.
"""

from __future__ import annotations


from mrtpp.baselines.paths.grid import GridPlanner
from mrtpp.baselines.paths.grid_search import SQRT2, GridSearch, next_node, open_neighbour, relax, search_kernel


@search_kernel
def astar_successors(cur, free, nx, ny, state, g, parent, seen, closed, heap, heap_f, heap_h, pos) -> int:
    """Relax the open neighbours of ``cur``, a straight step costing 1 and a diagonal one ``sqrt(2)``;
    returns the cells examined (8)."""
    row = cur // nx
    col = cur % nx
    g_cur = g[cur]
    for k in range(8):
        nb = open_neighbour(row, col, k, free, nx, ny, closed, state[0])
        if nb >= 0:
            relax(nb, cur, g_cur + (SQRT2 if k >= 4 else 1.0), nx, state, g, parent, seen, heap, heap_f, heap_h,
                  pos)
    return 8


@search_kernel
def astar_step(budget, free, nx, ny, state, g, parent, seen, closed, heap, heap_f, heap_h, pos) -> int:
    """Expand cells until ``budget`` neighbour cells were examined; RUNNING, FOUND or EXHAUSTED."""
    until = state[4] + budget
    while True:
        cur = next_node(until, state, closed, heap, heap_f, heap_h, pos)
        if cur < 0:
            return cur
        state[4] += astar_successors(cur, free, nx, ny, state, g, parent, seen, closed, heap, heap_f, heap_h, pos)


class AStarSearch(GridSearch):
    """Resumable A* over a flat free-cell array (see :class:`~mrtpp.baselines.paths.grid_search.GridSearch`)."""

    def _step(self, budget: int) -> int:
        return int(astar_step(budget, self.free, self.nx, self.ny, *self.arrays))


class AStarPlanner(GridPlanner):
    """A* on the grid of the collision polygons, then the shared smoothing (registry ``astar``).

    Parameters: those of :class:`~mrtpp.baselines.paths.grid.GridPlanner`.
    """

    name = "astar"
    search_class = AStarSearch
