"""The resumable best-first search that A*, JPS and Neural A* share (the paper's Fig. 3 grid baselines, Section V-A).

What is shared
    The open list, an indexed binary heap keyed by ``(f, h)`` (smaller ``f`` first, ties to the smaller
    ``h``, the deeper node) with decrease-key; per cell the cost ``g`` of the best way found so far, its
    parent link and a closed flag (an expanded node is never reopened); the expansion loop's common part,
    :func:`next_node` (stop at an empty queue, at the end of a chunk or at the goal; close and count the
    node); recording and queueing an improved node (:func:`improves`, :func:`reach`); the 8-connected moves
    without corner cutting (:func:`open_neighbour`); the octile heuristic; the node chain from the goal's
    parent links; and the time limit. Each planner keeps what is its own: which successors a node has and
    what reaching one costs (A*'s 8 neighbours at 1 and ``sqrt(2)`` in :mod:`~mrtpp.baselines.paths.astar`,
    JPS's jump points in :mod:`~mrtpp.baselines.paths.jps`, the learned costs and the authors' order in
    :mod:`~mrtpp.baselines.paths.neural_astar.planner`), and a step kernel that alternates
    :func:`next_node` with its successors until :func:`next_node` returns a status.

Time limit (the paper's 1499.99 ms rule)
    numba code cannot read the clock, so a search runs in chunks: a step kernel returns to Python after
    about :data:`CHUNK_CELLS` cells of work (cells examined: 8 per A* or Neural A* expansion, every cell a
    JPS jump scans), Python reads ``time.perf_counter`` and stops the query when its deadline has passed.
    A query therefore overruns its limit by at most one chunk, measured at about 3 ms for A*, 2 ms for
    Neural A* and 0.4 ms for JPS on the large map's 1230 x 810 grid.

State
    Arrays are allocated once per grid; a query stamp marks which entries belong to the current query, so
    nothing is cleared between queries. ``state`` holds: 0 the query stamp, 1 the heap size, 2 the start,
    3 the goal, 4 the cells of work done, 5 the nodes expanded. Cells are flat row-major indices.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

CHUNK_CELLS = 20_000
"""Cells of search work between two clock reads."""

RUNNING = -1
FOUND = -2
EXHAUSTED = -3
"""Step statuses: negative, so that :func:`next_node` returns either a cell to expand or one of them."""

SQRT2 = math.sqrt(2.0)

search_kernel = njit(cache=True, inline="always")
"""How every kernel of the grid searches is compiled: cached, and each helper inlined into the kernel that
calls it.

Called as separate compiled functions, these small per-node helpers made A* and Neural A* 1.5 to 1.9
times slower than one search written as a single function (each call reference-counts every array it
passes); inlined, the step kernels are that single function again. JPS's jumps, which scan many cells per
call, stay separate kernels (``njit(cache=True)``): inlined into one another they took seconds longer to
compile and ran slower.
"""

# Neighbour offsets: 4 straight moves, then 4 diagonal ones.
DROW = np.array([0, 1, 0, -1, 1, 1, -1, -1], dtype=np.int64)
DCOL = np.array([1, 0, -1, 0, 1, -1, -1, 1], dtype=np.int64)


@search_kernel
def diagonal_cells(dr: int, dc: int, diagonal_step: float) -> float:
    """Length in cells of the shortest move by ``dr`` rows and ``dc`` columns (both >= 0) on an empty grid
    whose straight steps cost 1 and diagonal ones ``diagonal_step``."""
    lo = min(dr, dc)
    return float(max(dr, dc) - lo) + diagonal_step * float(lo)


@search_kernel
def octile_cells(a: int, b: int, nx: int) -> float:
    """Octile distance in cells between flat cell indices ``a`` and ``b`` of a grid ``nx`` wide."""
    return diagonal_cells(abs(a // nx - b // nx), abs(a % nx - b % nx), SQRT2)


@search_kernel
def open_neighbour(row: int, col: int, k: int, free, nx: int, ny: int, closed, stamp: int) -> int:
    """Flat index of neighbour ``k`` (:data:`DROW`, :data:`DCOL`; diagonal when ``k >= 4``) of cell
    ``(row, col)``, or -1 when it is off the grid, blocked, closed in query ``stamp``, or a diagonal that
    cuts a corner (one of the two cells it passes between is blocked)."""
    r = row + DROW[k]
    c = col + DCOL[k]
    if r < 0 or r >= ny or c < 0 or c >= nx:
        return -1
    nb = r * nx + c
    if not free[nb] or closed[nb] == stamp:
        return -1
    if k >= 4 and not (free[row * nx + c] and free[r * nx + col]):
        return -1
    return nb


@search_kernel
def heap_less(i: int, j: int, heap_f: np.ndarray, heap_h: np.ndarray) -> bool:
    """Order of heap slots: smaller ``f`` first, then smaller ``h`` (the deeper node)."""
    return heap_f[i] < heap_f[j] or (heap_f[i] == heap_f[j] and heap_h[i] < heap_h[j])


@search_kernel
def _heap_swap(i, j, heap, heap_f, heap_h, pos):
    ci = heap[i]
    cj = heap[j]
    heap[i] = cj
    heap[j] = ci
    pos[cj] = i
    pos[ci] = j
    fi = heap_f[i]
    heap_f[i] = heap_f[j]
    heap_f[j] = fi
    hi = heap_h[i]
    heap_h[i] = heap_h[j]
    heap_h[j] = hi


@search_kernel
def heap_sift_up(i: int, heap, heap_f, heap_h, pos) -> None:
    """Move slot ``i`` of the indexed binary heap up until its parent is not larger."""
    while i > 0:
        parent = (i - 1) // 2
        if not heap_less(i, parent, heap_f, heap_h):
            break
        _heap_swap(i, parent, heap, heap_f, heap_h, pos)
        i = parent


@search_kernel
def heap_push_or_decrease(cell: int, f: float, h: float, state, heap, heap_f, heap_h, pos) -> None:
    """Insert ``cell`` with key ``(f, h)``, or lower its key when ``pos[cell] >= 0`` (already queued).

    ``state[1]`` is the heap size; ``pos[cell]`` is the cell's slot, -1 when it is not queued.
    """
    i = pos[cell]
    if i < 0:
        i = state[1]
        state[1] += 1
        heap[i] = cell
        pos[cell] = i
    heap_f[i] = f
    heap_h[i] = h
    heap_sift_up(i, heap, heap_f, heap_h, pos)


@search_kernel
def heap_pop(state, heap, heap_f, heap_h, pos) -> int:
    """Remove and return the cell with the smallest key (the heap must not be empty)."""
    top = heap[0]
    pos[top] = -1
    state[1] -= 1
    size = state[1]
    if size > 0:
        last = heap[size]
        heap[0] = last
        heap_f[0] = heap_f[size]
        heap_h[0] = heap_h[size]
        pos[last] = 0
        i = 0
        while True:
            left = 2 * i + 1
            if left >= size:
                break
            child = left
            if left + 1 < size and heap_less(left + 1, left, heap_f, heap_h):
                child = left + 1
            if not heap_less(child, i, heap_f, heap_h):
                break
            _heap_swap(i, child, heap, heap_f, heap_h, pos)
            i = child
    return top


@search_kernel
def improves(cell: int, g_new: float, stamp: int, seen, g) -> bool:
    """Whether reaching ``cell`` at cost ``g_new`` is its first way in query ``stamp`` or a cheaper one."""
    return seen[cell] != stamp or g_new < g[cell]


@search_kernel
def reach(cell, cur, g_new, f, h, state, g, parent, seen, heap, heap_f, heap_h, pos) -> None:
    """Record ``cell`` as reached from ``cur`` at cost ``g_new`` and queue it with key ``(f, h)``."""
    seen[cell] = state[0]
    g[cell] = g_new
    parent[cell] = cur
    heap_push_or_decrease(cell, f, h, state, heap, heap_f, heap_h, pos)


@search_kernel
def relax(cell, cur, g_new, nx, state, g, parent, seen, heap, heap_f, heap_h, pos) -> None:
    """Reach ``cell`` from ``cur`` at cost ``g_new`` if that improves it, keyed ``f = g + h`` with the
    octile ``h`` to the goal (A*, JPS)."""
    if improves(cell, g_new, state[0], seen, g):
        h = octile_cells(cell, state[3], nx)
        reach(cell, cur, g_new, g_new + h, h, state, g, parent, seen, heap, heap_f, heap_h, pos)


@search_kernel
def next_node(until, state, closed, heap, heap_f, heap_h, pos) -> int:
    """The next node a step kernel expands, closed and counted in ``state[5]``; or the step's status.

    Returns EXHAUSTED when the queue is empty, RUNNING when ``state[4]`` reached ``until`` cells of work
    (the chunk's end), FOUND when the goal is popped; otherwise the popped cell.
    """
    if state[1] == 0:
        return EXHAUSTED
    if state[4] >= until:
        return RUNNING
    cur = heap_pop(state, heap, heap_f, heap_h, pos)
    if cur == state[3]:
        return FOUND
    closed[cur] = state[0]
    state[5] += 1
    return cur


@search_kernel
def search_begin(state, g, parent, seen, heap, heap_f, heap_h, pos) -> None:
    """Queue the start cell ``state[2]`` of a new query; alone in the queue, its key is never compared."""
    reach(state[2], -1, 0.0, 0.0, 0.0, state, g, parent, seen, heap, heap_f, heap_h, pos)


class GridSearch:
    """A resumable best-first search over an occupancy grid's flat ``free`` array (module docstring).

    Subclasses (A*, JPS, Neural A*) provide ``_step(budget) -> RUNNING | FOUND | EXHAUSTED``, a step
    kernel called with their own arguments and :attr:`arrays`, which expands nodes until about
    ``budget`` cells of work were done and leaves each node's predecessor in ``parent`` and its cost in
    ``g`` (its path length in cells for A* and JPS).

    Parameters
    ----------
    free : (ny * nx,) uint8 free-cell flags, row-major.
    nx, ny : grid size.

    Attributes
    ----------
    arrays : the search state a step kernel takes after its own arguments: ``state, g, parent, seen,
        closed, heap, heap_f, heap_h, pos``.
    """

    def __init__(self, free: np.ndarray, nx: int, ny: int) -> None:
        self.free = np.ascontiguousarray(free, dtype=np.uint8).reshape(-1)
        if self.free.size != nx * ny:
            raise ValueError(f"free has {self.free.size} cells, expected {nx} x {ny}")
        self.nx, self.ny = int(nx), int(ny)
        n = self.free.size
        self.g = np.zeros(n)
        self.parent = np.full(n, -1, dtype=np.int32)
        self.seen = np.zeros(n, dtype=np.int32)
        self.closed = np.zeros(n, dtype=np.int32)
        self.heap = np.zeros(n, dtype=np.int32)
        self.heap_f = np.zeros(n)
        self.heap_h = np.zeros(n)
        self.pos = np.full(n, -1, dtype=np.int32)
        self.state = np.zeros(6, dtype=np.int64)
        self.arrays = (self.state, self.g, self.parent, self.seen, self.closed, self.heap, self.heap_f,
                       self.heap_h, self.pos)

    def _new_query(self, start: int, goal: int) -> None:
        if self.state[0] >= np.iinfo(np.int32).max - 1:
            self.seen[:] = 0
            self.closed[:] = 0
            self.state[0] = 0
        self.pos[self.heap[: self.state[1]]] = -1
        self.state[0] += 1
        self.state[1] = 0
        self.state[2] = start
        self.state[3] = goal
        self.state[4] = 0
        self.state[5] = 0

    def search(self, start: int, goal: int, deadline_s: float = math.inf):
        """Cheapest node chain from ``start`` to ``goal`` (flat indices of free cells).

        Parameters
        ----------
        start, goal : flat cell indices.
        deadline_s : ``time.perf_counter()`` value after which the search gives up.

        Returns
        -------
        ``(nodes, cost)``: the node chain (every cell for A* and Neural A*, the jump points for JPS) and
        its cost (the length in cells for A* and JPS); ``None`` when no path exists; ``"timeout"`` when
        the deadline passed.
        """
        if not (self.free[start] and self.free[goal]):
            return None
        self._new_query(start, goal)
        search_begin(self.state, self.g, self.parent, self.seen, self.heap, self.heap_f, self.heap_h, self.pos)
        while True:
            status = self._step(CHUNK_CELLS)
            if status == FOUND:
                return self._chain(), float(self.g[goal])
            if status == EXHAUSTED:
                return None
            if time.perf_counter() > deadline_s:
                return "timeout"

    @property
    def work_cells(self) -> int:
        """Cells of work the last search did (8 per A* or Neural A* expansion, JPS: cells its jumps scanned)."""
        return int(self.state[4])

    @property
    def expansions(self) -> int:
        """Nodes the last search expanded (popped and not the goal: cells, or jump points for JPS)."""
        return int(self.state[5])

    def _step(self, budget: int) -> int:
        raise NotImplementedError

    def _chain(self) -> np.ndarray:
        """Parent chain from the goal back to the start, returned start first."""
        chain = [int(self.state[3])]
        while chain[-1] != self.state[2]:
            chain.append(int(self.parent[chain[-1]]))
        return np.array(chain[::-1], dtype=np.int64)
