"""Jump point search (Harabor and Grastien, AAAI 2011): a Fig. 3 baseline (Section V-A).

JPS is A* over *jump points* only: from a node it scans straight and diagonal lines of free cells and
stops at the goal or at a cell with a forced neighbour; the cells in between are never queued. Its
costs equal A*'s on the same grid (both are optimal there). The grid, the start/goal rule and the
smoothing are those of :mod:`mrtpp.baselines.paths.grid`, the open list, the loop and the time limit
those of :mod:`mrtpp.baselines.paths.grid_search`; the heuristic is octile.

The pruning rules below are derived for the grid used here (no corner cutting: a diagonal move needs
both cells it passes between free), which differs from the paper's grid model:

- Arriving diagonally at ``n`` (direction ``(dr, dc)``): the natural successors are ``(dr, 0)``,
  ``(0, dc)`` and ``(dr, dc)``; there are no forced neighbours, since both cells beside the parent are
  free and every other neighbour of ``n`` is at least as short a reach from the parent without ``n``.
- Arriving straight at ``n`` along columns (``(0, dc)``): the natural successor is ``(0, dc)``; for each
  side ``s`` in ``{-1, +1}``, when the cell beside ``n`` (row ``+s``) is free but the cell beside the
  parent is blocked, that side cell and the diagonal ahead of it are forced, adding the directions
  ``(s, 0)`` and ``(s, dc)``. Straight moves along rows are symmetric.
- A straight scan stops at a cell with a forced neighbour; a diagonal scan stops at a cell from which
  a straight scan along either of its two components finds a jump point (or the goal).
- Ties between equal-length paths are pruned in favour of diagonal-first paths, as in the original.

The raw path is the chain of jump points from the start's cell to the goal's (consecutive ones lie on
a common straight or diagonal line); the shared shortcut smoothing runs on those points, as the
paper's pipeline smooths each planner's own raw path. :meth:`JPSSearch.expand` gives the full cells.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mrtpp.baselines.paths.grid import GridPlanner
from mrtpp.baselines.paths.grid_search import DCOL, DROW, GridSearch, next_node, octile_cells, relax, search_kernel


@search_kernel
def _free(free, nx, ny, r, c):
    return 0 <= r < ny and 0 <= c < nx and free[r * nx + c] != 0


@njit(cache=True)
def _jump_straight(free, nx, ny, row, col, dr, dc, goal):
    """Scan from ``(row, col)`` along a straight direction: (jump point or -1, cells scanned)."""
    r = row
    c = col
    scanned = 0
    while True:
        r += dr
        c += dc
        scanned += 1
        if not _free(free, nx, ny, r, c):
            return -1, scanned
        cell = r * nx + c
        if cell == goal:
            return cell, scanned
        if dr == 0:
            for s in (-1, 1):
                if _free(free, nx, ny, r + s, c) and not _free(free, nx, ny, r + s, c - dc):
                    return cell, scanned
        else:
            for s in (-1, 1):
                if _free(free, nx, ny, r, c + s) and not _free(free, nx, ny, r - dr, c + s):
                    return cell, scanned


@njit(cache=True)
def _jump(free, nx, ny, row, col, dr, dc, goal):
    """Scan from ``(row, col)`` in direction ``(dr, dc)``: (jump point or -1, cells scanned)."""
    if dr == 0 or dc == 0:
        return _jump_straight(free, nx, ny, row, col, dr, dc, goal)
    r = row
    c = col
    scanned = 0
    while True:
        if not (_free(free, nx, ny, r + dr, c) and _free(free, nx, ny, r, c + dc)
                and _free(free, nx, ny, r + dr, c + dc)):
            return -1, scanned
        r += dr
        c += dc
        scanned += 1
        cell = r * nx + c
        if cell == goal:
            return cell, scanned
        found, count = _jump_straight(free, nx, ny, r, c, 0, dc, goal)
        scanned += count
        if found >= 0:
            return cell, scanned
        found, count = _jump_straight(free, nx, ny, r, c, dr, 0, goal)
        scanned += count
        if found >= 0:
            return cell, scanned


@search_kernel
def _sign(v):
    return (v > 0) - (v < 0)


@njit(cache=True)
def _directions(free, nx, ny, cur, par, out):
    """Pruned successor directions of ``cur`` reached from ``par`` (-1 at the start); returns the count."""
    row = cur // nx
    col = cur % nx
    if par < 0:
        for k in range(8):
            out[k, 0] = DROW[k]
            out[k, 1] = DCOL[k]
        return 8
    dr = _sign(row - par // nx)
    dc = _sign(col - par % nx)
    if dr != 0 and dc != 0:
        out[0, 0] = dr
        out[0, 1] = 0
        out[1, 0] = 0
        out[1, 1] = dc
        out[2, 0] = dr
        out[2, 1] = dc
        return 3
    out[0, 0] = dr
    out[0, 1] = dc
    n = 1
    for s in (-1, 1):
        if dr == 0:
            forced = _free(free, nx, ny, row + s, col) and not _free(free, nx, ny, row + s, col - dc)
            if forced:
                out[n, 0] = s
                out[n, 1] = 0
                out[n + 1, 0] = s
                out[n + 1, 1] = dc
                n += 2
        else:
            forced = _free(free, nx, ny, row, col + s) and not _free(free, nx, ny, row - dr, col + s)
            if forced:
                out[n, 0] = 0
                out[n, 1] = s
                out[n + 1, 0] = dr
                out[n + 1, 1] = s
                n += 2
    return n


@njit(cache=True)
def jps_successors(cur, free, nx, ny, dirs, state, g, parent, seen, closed, heap, heap_f, heap_h, pos) -> int:
    """Relax the jump points found from ``cur`` along its pruned directions (written into ``dirs``), each
    at its octile distance; returns the cells the jumps scanned."""
    row = cur // nx
    col = cur % nx
    scanned = 0
    for k in range(_directions(free, nx, ny, cur, parent[cur], dirs)):
        jp, count = _jump(free, nx, ny, row, col, dirs[k, 0], dirs[k, 1], state[3])
        scanned += count
        if jp >= 0 and closed[jp] != state[0]:
            relax(jp, cur, g[cur] + octile_cells(cur, jp, nx), nx, state, g, parent, seen, heap, heap_f, heap_h, pos)
    return scanned


@njit(cache=True)
def jps_step(budget, free, nx, ny, dirs, state, g, parent, seen, closed, heap, heap_f, heap_h, pos) -> int:
    """Expand jump points until about ``budget`` cells were scanned; RUNNING, FOUND or EXHAUSTED.

    ``dirs`` is an (8, 2) int64 buffer for the pruned directions of the node being expanded.
    """
    until = state[4] + budget
    while True:
        cur = next_node(until, state, closed, heap, heap_f, heap_h, pos)
        if cur < 0:
            return cur
        state[4] += jps_successors(cur, free, nx, ny, dirs, state, g, parent, seen, closed, heap, heap_f, heap_h,
                                   pos)


class JPSSearch(GridSearch):
    """Resumable jump point search over a flat free-cell array (see :class:`GridSearch`)."""

    def __init__(self, free: np.ndarray, nx: int, ny: int) -> None:
        super().__init__(free, nx, ny)
        self.dirs = np.empty((8, 2), dtype=np.int64)

    def _step(self, budget: int) -> int:
        return int(jps_step(budget, self.free, self.nx, self.ny, self.dirs, *self.arrays))

    def expand(self, jump_points: np.ndarray) -> np.ndarray:
        """Every cell of a jump-point chain, start to goal (consecutive points share a line)."""
        cells = [int(jump_points[0])]
        for a, b in zip(jump_points[:-1], jump_points[1:]):
            ra, ca = divmod(int(a), self.nx)
            rb, cb = divmod(int(b), self.nx)
            steps = max(abs(rb - ra), abs(cb - ca))
            dr, dc = np.sign(rb - ra), np.sign(cb - ca)
            cells.extend((ra + dr * i) * self.nx + ca + dc * i for i in range(1, steps + 1))
        return np.array(cells, dtype=np.int64)


class JPSPlanner(GridPlanner):
    """Jump point search on the grid of the collision polygons, then the shared smoothing (``jps``).

    Parameters: those of :class:`~mrtpp.baselines.paths.grid.GridPlanner`.
    """

    name = "jps"
    search_class = JPSSearch
