"""Free space of a map: how much the obstacles cover and the obstacles inflated by a robot's offset.

The paper's large map has obstacles on 17% of its area (Section V-B); the planners see every obstacle
offset outward by the collision offset ``r + 2e`` (Section IV-A), and a map suits a robot when the free
space left by those offset obstacles is one connected piece.
"""

from __future__ import annotations

import shapely
from shapely.geometry import Polygon, box

from mrtpp.maps.geometry import offset_polygon
from mrtpp.maps.model import PolygonMap, shapely_polygons

MITRE_LIMIT = 100.0
"""Mitre limit (a multiple of the offset) of every mitred shapely buffer of the maps package."""


def covered_fraction(pmap: PolygonMap) -> float:
    """Fraction of the task area covered by obstacles (the paper's "17% of the area" for the large map)."""
    area = box(*pmap.task_area)
    if not pmap.obstacles:
        return 0.0
    union = shapely.union_all(shapely_polygons(pmap.obstacles))
    return float(union.intersection(area).area / area.area)


def free_area_fraction(pmap: PolygonMap) -> float:
    """Fraction of the task area not covered by obstacles: ``1 - covered_fraction``."""
    return 1.0 - covered_fraction(pmap)


def inflated_obstacles(pmap: PolygonMap, distance_m: float) -> list[Polygon]:
    """Every obstacle offset outward by ``distance_m`` with mitred corners (Section IV-A inflation).

    The vertices are :func:`mrtpp.maps.geometry.offset_polygon`, i.e. exactly the planners' collision
    polygons; where that offset folds over itself (a notch narrower than twice the distance), the
    region is taken from shapely's mitred buffer instead, which resolves the fold.
    """
    out = []
    for vertices in pmap.obstacles:
        if distance_m == 0.0:
            out.append(Polygon(vertices))
            continue
        poly = Polygon(offset_polygon(vertices, distance_m))
        if not poly.is_valid:
            poly = Polygon(vertices).buffer(distance_m, join_style="mitre", mitre_limit=MITRE_LIMIT)
        out.append(poly)
    return out


def free_space_pieces(pmap: PolygonMap, inflate_m: float) -> int:
    """Number of connected pieces of the free space: bounds minus the obstacles inflated by ``inflate_m``.

    A robot whose collision offset is ``inflate_m`` can reach every free point from every other one
    exactly when this is 1.
    """
    free = box(*pmap.bounds).difference(shapely.union_all(inflated_obstacles(pmap, inflate_m)))
    return len(getattr(free, "geoms", [free])) if not free.is_empty else 0


