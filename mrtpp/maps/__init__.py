"""Polygon maps (Sections II and V of the paper), one job per module; callers import from ``mrtpp.maps``.

- :mod:`mrtpp.maps.model`: :class:`PolygonMap`, the built-in maps, the ``mrtpp-map/1`` format and its
  validation (:func:`load_map`, :func:`map_from_dict`, :func:`map_to_dict`, :func:`save_map`).
- :mod:`mrtpp.maps.freespace`: covered area, obstacles inflated by a robot's offset, connected pieces.
- :mod:`mrtpp.maps.raster`: the occupancy grid of the grid planners (:func:`rasterise`).
- :mod:`mrtpp.maps.generator`: the seeded generator of the built-in maps (:func:`generate_map`).
"""

from mrtpp.maps.freespace import covered_fraction, free_area_fraction, free_space_pieces, inflated_obstacles
from mrtpp.maps.generator import generate_map
from mrtpp.maps.model import (
    BUILTIN_SEEDS,
    FORMAT,
    MAPS_DIR,
    ROBOT_RADIUS_M,
    PolygonMap,
    builtin_map_names,
    load_map,
    map_from_dict,
    map_to_dict,
    save_map,
)
from mrtpp.maps.raster import OccupancyGrid, rasterise

__all__ = [
    "BUILTIN_SEEDS", "FORMAT", "MAPS_DIR", "ROBOT_RADIUS_M", "OccupancyGrid", "PolygonMap", "builtin_map_names",
    "covered_fraction", "free_area_fraction", "free_space_pieces", "generate_map", "inflated_obstacles",
    "load_map", "map_from_dict", "map_to_dict", "rasterise", "save_map",
]
