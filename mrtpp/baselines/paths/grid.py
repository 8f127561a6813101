"""Shared machinery of the grid planners A* and JPS (the paper's Fig. 3 baselines, Section V-A).

The grid
    An 8-connected occupancy grid over the map bounds at ``resolution_m`` (the paper: 0.25 m small,
    0.5 m medium, 5 m large), rasterised by :func:`mrtpp.maps.rasterise` from the shared collision
    polygons (:class:`~mrtpp.planning.collision.CollisionModel`, offset ``c = r + 2e``): a cell is blocked
    when its closed square touches a collision polygon; a cell whose centre lies outside the bounds is
    blocked too. Moves: 4 straight ones of cost 1 and 4 diagonal ones of cost ``sqrt(2)`` (in cells),
    a diagonal only when both cells it passes between are free (no corner cutting). So the segment
    between the centres of two neighbouring free cells stays at least half a cell inside free cells, and
    every raw cell path is collision-free against the collision polygons.

Start and goal
    The world start is joined to the cell holding it when that cell is free (the segment then stays in
    the cell). When that cell is blocked (the point is free but within a cell of a collision polygon),
    the rule is: take the nearest free cell, by distance from the point to the cell centre, among the
    cells at most :data:`ATTACH_RADIUS_CELLS` rows and columns away whose centre the point sees (the shared
    closed segment test); ties go to the first in row-major order. No such cell: the query fails. The
    goal is joined the same way. The raw path is ``start, cell centres..., goal``; it then goes through
    the shared :func:`~mrtpp.planning.smoothing.shortcut` against the collision polygons.

Time limit (the paper's 1499.99 ms rule)
    numba code cannot read the clock, so a search runs in chunks: the kernel returns to Python after
    about :data:`CHUNK_CELLS` cells of work (cells examined: 8 per A* expansion, every cell a JPS jump
    scans), Python reads ``time.perf_counter`` and stops the query when ``time_limit_ms`` has passed
    (``plan`` returns None). A query therefore overruns its limit by at most one chunk, measured at
    about 2 ms for A* and 1 ms for JPS on the large map's 1230 x 810 grid.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
from numba import njit

from mrtpp.maps.geometry import segment_hits_any_edge
from mrtpp.maps import rasterise
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel
from mrtpp.planning.smoothing import shortcut

DEFAULT_TIME_LIMIT_MS = 1499.99
"""The paper's per-query limit (Section V-A): a slower query is a failure."""

ATTACH_RADIUS_CELLS = 2
"""How far (in rows and columns) a start or goal in a blocked cell may look for a free cell to join."""

CHUNK_CELLS = 20_000
"""Cells of search work between two clock reads."""

RUNNING = 0
FOUND = 1
EXHAUSTED = 2
SQRT2 = math.sqrt(2.0)

# Neighbour offsets: 4 straight moves, then 4 diagonal ones.
DROW = np.array([0, 1, 0, -1, 1, 1, -1, -1], dtype=np.int64)
DCOL = np.array([1, 0, -1, 0, 1, -1, -1, 1], dtype=np.int64)


@njit(cache=True)
def octile_cells(a: int, b: int, nx: int) -> float:
    """Octile distance in cells between flat cell indices ``a`` and ``b`` of a grid ``nx`` wide."""
    dr = abs(a // nx - b // nx)
    dc = abs(a % nx - b % nx)
    return float(max(dr, dc) - min(dr, dc)) + SQRT2 * float(min(dr, dc))


@njit(cache=True)
def heap_less(i: int, j: int, heap_f: np.ndarray, heap_h: np.ndarray) -> bool:
    """Order of heap slots: smaller ``f`` first, then smaller ``h`` (the deeper node)."""
    return heap_f[i] < heap_f[j] or (heap_f[i] == heap_f[j] and heap_h[i] < heap_h[j])


@njit(cache=True)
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


@njit(cache=True)
def heap_sift_up(i: int, heap, heap_f, heap_h, pos) -> None:
    """Move slot ``i`` of the indexed binary heap up until its parent is not larger."""
    while i > 0:
        parent = (i - 1) // 2
        if not heap_less(i, parent, heap_f, heap_h):
            break
        _heap_swap(i, parent, heap, heap_f, heap_h, pos)
        i = parent


@njit(cache=True)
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


@njit(cache=True)
def relax(cell, cur, g_new, goal, nx, stamp, state, g, parent, seen, heap, heap_f, heap_h, pos) -> None:
    """Reach ``cell`` from ``cur`` at cost ``g_new``: keep it if it improves ``cell`` and queue it (A*, JPS)."""
    if seen[cell] == stamp and not g_new < g[cell]:
        return
    seen[cell] = stamp
    g[cell] = g_new
    parent[cell] = cur
    h = octile_cells(cell, goal, nx)
    heap_push_or_decrease(cell, g_new + h, h, state, heap, heap_f, heap_h, pos)


@njit(cache=True)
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


@njit(cache=True)
def search_begin(state, g, parent, seen, heap, heap_f, heap_h, pos, nx) -> None:
    """Queue the start cell ``state[2]`` of a new query (stamp ``state[0]``, goal ``state[3]``)."""
    start = state[2]
    h = octile_cells(start, state[3], nx)
    seen[start] = state[0]
    g[start] = 0.0
    parent[start] = -1
    heap_push_or_decrease(start, h, h, state, heap, heap_f, heap_h, pos)


@njit(cache=True)
def attach_kernel(
    x, y, free, nx, ny, x0, y0, resolution_m, radius_cells,
    edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets,
):
    """Flat index of the cell a free world point joins (see the module docstring), or -1."""
    col = int(math.floor((x - x0) / resolution_m))
    row = int(math.floor((y - y0) / resolution_m))
    col = min(max(col, 0), nx - 1)
    row = min(max(row, 0), ny - 1)
    if free[row * nx + col]:
        return row * nx + col
    best = -1
    best_d = np.inf
    for r in range(max(row - radius_cells, 0), min(row + radius_cells + 1, ny)):
        for c in range(max(col - radius_cells, 0), min(col + radius_cells + 1, nx)):
            if not free[r * nx + c]:
                continue
            cx = x0 + (c + 0.5) * resolution_m
            cy = y0 + (r + 0.5) * resolution_m
            d = math.sqrt((cx - x) * (cx - x) + (cy - y) * (cy - y))
            if not d < best_d:
                continue
            if segment_hits_any_edge(
                x, y, cx, cy, edge_start, edge_end, obstacle_bbox, obstacle_edge_offsets
            ):
                continue
            best = r * nx + c
            best_d = d
    return best


def default_resolution_m(bounds: Sequence[float], robot_radius_m: float) -> float:
    """Cell side used when none is given: ``max(robot radius, longer side of the bounds / 1230)``.

    With the built-in maps' robot radii this is the paper's 0.25 m (small), 0.5 m (medium) and 5 m
    (large, 1230 x 810 cells).
    """
    xmin, ymin, xmax, ymax = bounds
    return max(float(robot_radius_m), max(xmax - xmin, ymax - ymin) / 1230.0)


class OccupancyGridModel:
    """The free cells of a map's collision polygons at one resolution, flat for the numba searches.

    Parameters
    ----------
    pmap : a map with ``.obstacles``, ``.bounds`` (see :class:`mrtpp.maps.PolygonMap`).
    model : the map's shared collision model.
    resolution_m : cell side in metres.

    Attributes
    ----------
    free : (ny * nx,) uint8, 1 for a free cell; cell ``(row, col)`` is ``row * nx + col``.
    nx, ny : grid size in columns and rows.
    origin : ``(x0, y0)``, the lower-left corner of cell 0.
    resolution_m : cell side in metres.
    """

    def __init__(self, pmap, model: CollisionModel, resolution_m: float) -> None:
        grid = rasterise(pmap, resolution_m, model.collision_offset_m)
        self.ny, self.nx = grid.blocked.shape
        self.origin = (float(grid.origin[0]), float(grid.origin[1]))
        self.resolution_m = float(grid.resolution_m)
        rows, cols = np.indices(grid.blocked.shape)
        centres = grid.cell_to_world(np.stack((rows, cols), axis=-1))
        xmin, ymin, xmax, ymax = model.bounds
        outside = (centres[..., 0] > xmax) | (centres[..., 1] > ymax)
        outside |= (centres[..., 0] < xmin) | (centres[..., 1] < ymin)
        self.free = np.ascontiguousarray(~(grid.blocked | outside), dtype=np.uint8).reshape(-1)

    def centres(self, cells: np.ndarray) -> np.ndarray:
        """(k, 2) world centres in metres of flat cell indices."""
        cells = np.asarray(cells, dtype=np.int64)
        x = self.origin[0] + (cells % self.nx + 0.5) * self.resolution_m
        y = self.origin[1] + (cells // self.nx + 0.5) * self.resolution_m
        return np.column_stack((x, y))

    def attach(self, point: Sequence[float], model: CollisionModel) -> int:
        """Flat index of the free cell a free world point joins, -1 if none (module docstring)."""
        return int(attach_kernel(
            float(point[0]), float(point[1]), self.free, self.nx, self.ny, self.origin[0],
            self.origin[1], self.resolution_m, ATTACH_RADIUS_CELLS,
            model.edge_start, model.edge_end, model.obstacle_bbox, model.obstacle_edge_offsets,
        ))


class GridSearch:
    """A resumable best-first search over an :class:`OccupancyGridModel`'s flat ``free`` array.

    Subclasses (A*, JPS) provide ``_step(budget) -> RUNNING | FOUND | EXHAUSTED``, which expands nodes
    until about ``budget`` cells of work were done, counts them in ``state[5]`` (:attr:`expansions`)
    and leaves each node's predecessor in ``parent`` and its path length in cells in ``g``. State arrays are
    allocated once per grid; a query stamp marks which entries belong to the current query, so nothing
    is cleared between queries.

    Parameters
    ----------
    free : (ny * nx,) uint8 free-cell flags, row-major.
    nx, ny : grid size.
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
        # state: query stamp, heap size, start, goal, work counter, expansions
        self.state = np.zeros(6, dtype=np.int64)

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
        """Shortest cell path from ``start`` to ``goal`` (flat indices of free cells).

        Parameters
        ----------
        start, goal : flat cell indices.
        deadline_s : ``time.perf_counter()`` value after which the search gives up.

        Returns
        -------
        ``(nodes, cost_cells)``: the node chain (every cell for A*, the jump points for JPS) and its
        length in cells; ``None`` when no path exists; ``"timeout"`` when the deadline passed.
        """
        if not (self.free[start] and self.free[goal]):
            return None
        self._new_query(start, goal)
        search_begin(self.state, self.g, self.parent, self.seen, self.heap, self.heap_f, self.heap_h,
                     self.pos, self.nx)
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
        """Cells of work the last search did (8 per A* expansion, JPS: cells its jumps scanned)."""
        return int(self.state[4])

    @property
    def expansions(self) -> int:
        """Nodes the last search expanded (popped and not the goal: cells for A*, jump points for JPS)."""
        return int(self.state[5])

    def _step(self, budget: int) -> int:
        raise NotImplementedError

    def _chain(self) -> np.ndarray:
        """Parent chain from the goal back to the start, returned start first."""
        chain = [int(self.state[3])]
        while chain[-1] != self.state[2]:
            chain.append(int(self.parent[chain[-1]]))
        return np.array(chain[::-1], dtype=np.int64)


class GridPlanner(PathPlannerBase):
    """Common ``plan`` of the grid planners: grid, start/goal attachment, search, shared smoothing.

    Parameters
    ----------
    pmap : a map with ``.obstacles`` and ``.bounds``.
    robot_radius_m : robot disc radius in metres.
    resolution_m : grid cell side in metres; default :func:`default_resolution_m`.
    time_limit_ms : per-query limit; a query past it returns None (the paper's failure rule).

    Attributes
    ----------
    last_expansions : nodes the last query's search expanded (None when no search ran), for the
        ``expansions`` column of ``mrtpp paths``.
    """

    name = "grid"
    time_limited = True  # takes ``time_limit_ms``
    search_class: type[GridSearch] = GridSearch

    def __init__(
        self, pmap, robot_radius_m: float = 2.5, resolution_m: float | None = None,
        time_limit_ms: float = DEFAULT_TIME_LIMIT_MS,
    ) -> None:
        if resolution_m is None:
            resolution_m = default_resolution_m(pmap.bounds, robot_radius_m)
        if not resolution_m > 0.0:
            raise ValueError(f"resolution_m must be positive, got {resolution_m}")
        if not time_limit_ms > 0.0:
            raise ValueError(f"time_limit_ms must be positive, got {time_limit_ms}")
        self.model = CollisionModel.from_map(pmap, robot_radius_m)
        self.grid = OccupancyGridModel(pmap, self.model, resolution_m)
        self.searcher = self.search_class(self.grid.free, self.grid.nx, self.grid.ny)
        self.time_limit_ms = float(time_limit_ms)
        self.last_expansions: int | None = None
        self.params = {"robot_radius_m": float(robot_radius_m), "resolution_m": float(resolution_m),
                       "time_limit_ms": self.time_limit_ms}

    def cell_path(self, start: Sequence[float], goal: Sequence[float], deadline_s: float = math.inf):
        """The raw search result for a world query: ``(nodes, cost_cells)``, None, or ``"timeout"``.

        ``nodes`` are flat cell indices from the start's cell to the goal's cell (see
        :meth:`GridSearch.search`); ``cost_cells`` is the octile length in cells.
        """
        self.last_expansions = None
        if not (self.model.point_free(start) and self.model.point_free(goal)):
            return None
        s = self.grid.attach(start, self.model)
        g = self.grid.attach(goal, self.model)
        if s < 0 or g < 0:
            return None
        result = self.searcher.search(s, g, deadline_s)
        self.last_expansions = self.searcher.expansions
        return result

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """Plan one path; None when start or goal is not free, no path exists or the time limit passed.

        Parameters
        ----------
        start, goal : (x, y) in metres.

        Returns
        -------
        The shortcut-smoothed path ``start, ..., goal``, or None.
        """
        result = self.cell_path(start, goal, time.perf_counter() + self.time_limit_ms / 1000.0)
        if result is None or isinstance(result, str):
            return None
        nodes, _ = result
        points = np.vstack([np.asarray(start, dtype=np.float64).reshape(1, 2),
                            self.grid.centres(nodes),
                            np.asarray(goal, dtype=np.float64).reshape(1, 2)])
        return Path.from_points(shortcut(points, self.model))
