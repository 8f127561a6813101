"""Rasterising a polygon map into the occupancy grid of the grid planners (A* and JPS, Fig. 3).

The paper's Fig. 3 runs the grid planners at 0.25, 0.5 and 5 m cells on the small, medium and large
maps (Section V-A); a cell is blocked when it touches an obstacle offset by the collision offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from mrtpp.maps.freespace import inflated_obstacles
from mrtpp.maps.model import PolygonMap


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A square-cell grid over a map's bounds for the grid planners.

    Attributes
    ----------
    blocked : (ny, nx) bool; ``blocked[row, col]`` covers
        ``[x0 + col * res, x0 + (col + 1) * res] x [y0 + row * res, y0 + (row + 1) * res]``.
    origin : ``(x0, y0)``, the lower-left corner of cell (0, 0) (the map's ``xmin, ymin``).
    resolution_m : cell side in metres.
    """

    blocked: np.ndarray
    origin: tuple[float, float]
    resolution_m: float

    def world_to_cell(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) int64 ``(row, col)`` of the cells holding the points; see :meth:`inside`.

        A point on the upper edge of the grid belongs to the last row or column.
        """
        p = np.asarray(points, dtype=np.float64)
        ny, nx = self.blocked.shape
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((p[..., 1] - self.origin[1]) / self.resolution_m).astype(np.int64)
        col = np.where((col == nx) & (p[..., 0] == self.origin[0] + nx * self.resolution_m), nx - 1, col)
        row = np.where((row == ny) & (p[..., 1] == self.origin[1] + ny * self.resolution_m), ny - 1, row)
        return np.stack((row, col), axis=-1)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """(..., 2) float64 ``(x, y)`` centres of the ``(row, col)`` cells."""
        c = np.asarray(cells)
        x = self.origin[0] + (c[..., 1] + 0.5) * self.resolution_m
        y = self.origin[1] + (c[..., 0] + 0.5) * self.resolution_m
        return np.stack((x, y), axis=-1)

    def inside(self, cells: np.ndarray) -> np.ndarray:
        """(...,) bool: do the ``(row, col)`` cells exist (lie within the bounds)?"""
        c = np.asarray(cells)
        ny, nx = self.blocked.shape
        return (c[..., 0] >= 0) & (c[..., 0] < ny) & (c[..., 1] >= 0) & (c[..., 1] < nx)


def rasterise(pmap: PolygonMap, resolution_m: float, inflate_m: float) -> OccupancyGrid:
    """Occupancy grid of a map: a cell is blocked when it touches an obstacle inflated by ``inflate_m``.

    Cells are closed squares, so a cell that only shares an edge or a corner with an inflated obstacle
    is blocked too. The grid covers the bounds, ``ceil(width / resolution)`` columns by
    ``ceil(height / resolution)`` rows; there are no cells outside the bounds (the last row and
    column stick out when the size is not a multiple of the resolution).

    Parameters
    ----------
    pmap : the map.
    resolution_m : cell side in metres (the paper's Fig. 3 uses 0.25, 0.5 and 5 m).
    inflate_m : offset of the obstacles in metres, e.g. the collision offset ``r + 2e``.

    Complexity: one vectorised shapely test per cell of each inflated obstacle's bounding box.
    """
    if not resolution_m > 0.0:
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    xmin, ymin, xmax, ymax = pmap.bounds
    nx = max(1, math.ceil((xmax - xmin) / resolution_m - 1e-9))
    ny = max(1, math.ceil((ymax - ymin) / resolution_m - 1e-9))
    blocked = np.zeros((ny, nx), dtype=bool)
    for poly in inflated_obstacles(pmap, inflate_m):
        bx0, by0, bx1, by1 = poly.bounds
        c0 = max(0, math.floor((bx0 - xmin) / resolution_m) - 1)
        c1 = min(nx - 1, math.floor((bx1 - xmin) / resolution_m) + 1)
        r0 = max(0, math.floor((by0 - ymin) / resolution_m) - 1)
        r1 = min(ny - 1, math.floor((by1 - ymin) / resolution_m) + 1)
        if c0 > c1 or r0 > r1:
            continue
        cols = np.arange(c0, c1 + 1)
        rows = np.arange(r0, r1 + 1)
        x_lo = xmin + cols * resolution_m
        y_lo = ymin + rows * resolution_m
        cells = shapely.box(x_lo[None, :], y_lo[:, None], x_lo[None, :] + resolution_m,
                            y_lo[:, None] + resolution_m)
        shapely.prepare(poly)
        blocked[r0:r1 + 1, c0:c1 + 1] |= shapely.intersects(poly, cells)
    return OccupancyGrid(blocked, (xmin, ymin), float(resolution_m))


