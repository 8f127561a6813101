"""An independent collision check with shapely, used to audit every planner's output.

It rebuilds the collision polygons with shapely's own mitred buffer (not :mod:`mrtpp.maps.geometry`), so a
bug in the planners' collision model cannot hide itself. Touching a collision polygon counts as a
collision, as in the planners' model (docs/reference-mode.md, 'Collision model').
"""

from __future__ import annotations

import numpy as np
import shapely

from mrtpp.maps import PolygonMap


class ShapelyCollisionCheck:
    """Collision polygons of ``pmap`` for a disc robot of ``robot_radius_m``, built by shapely."""

    def __init__(self, pmap: PolygonMap, robot_radius_m: float = 2.5) -> None:
        margin_m = min(robot_radius_m / 5.0, 1.2)
        offset_m = robot_radius_m + 2.0 * margin_m
        polygons = [shapely.Polygon(np.asarray(o)) for o in pmap.obstacles]
        self._inflated = shapely.union_all(
            [p.buffer(offset_m, join_style="mitre", mitre_limit=1e6) for p in polygons]
        )
        shapely.prepare(self._inflated)
        xmin, ymin, xmax, ymax = pmap.bounds
        self._bounds = shapely.box(xmin, ymin, xmax, ymax)

    def path_collision_free(self, points: np.ndarray) -> bool:
        """True when the polyline stays inside the bounds and touches no collision polygon."""
        points = np.asarray(points, dtype=np.float64)
        geometry = shapely.LineString(points) if len(points) > 1 else shapely.Point(points[0])
        return bool(self._bounds.covers(geometry) and not self._inflated.intersects(geometry))
