"""The grid, start/goal rule and ``plan`` of the grid planners A*, JPS and Neural A* (the paper's Fig. 3
baselines, Section V-A).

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

Search and time limit (the paper's 1499.99 ms rule)
    The search all grid planners share, with its clock reads between chunks of work, is
    :mod:`mrtpp.baselines.paths.grid_search`; a query past ``time_limit_ms`` fails (``plan`` returns None).
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np
from numba import njit

from mrtpp.baselines.paths.grid_search import GridSearch
from mrtpp.maps.geometry import segment_hits_any_edge
from mrtpp.maps import rasterise
from mrtpp.planning.base import Path, PathPlannerBase
from mrtpp.planning.collision import CollisionModel
from mrtpp.planning.smoothing import shortcut

DEFAULT_TIME_LIMIT_MS = 1499.99
"""The paper's per-query limit (Section V-A): a slower query is a failure."""

ATTACH_RADIUS_CELLS = 2
"""How far (in rows and columns) a start or goal in a blocked cell may look for a free cell to join."""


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


class GridPlanner(PathPlannerBase):
    """Common ``plan`` of the grid planners: grid, start/goal attachment, search, shared smoothing.

    Parameters
    ----------
    pmap : a map with ``.obstacles`` and ``.bounds``.
    robot_radius_m : robot disc radius in metres.
    resolution_m : grid cell side in metres (the paper: 0.25 small, 0.5 medium, 5 large); default
        :func:`default_resolution_m`.
    time_limit_ms : per-query limit in milliseconds; a query past it returns None (the paper's failure
        rule).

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
        return self._search(s, g, deadline_s)

    def _search(self, s: int, g: int, deadline_s: float):
        """Search between the attached cells ``s`` and ``g``; the result of :meth:`cell_path`."""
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
