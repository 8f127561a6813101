"""Polygon maps (Section II and Section V of the paper): the model and file format, rasterising, the generator.

Callers import every name from ``mrtpp.maps``.
"""

from mrtpp.maps.model import (
    BUILTIN_SEEDS,
    FORMAT,
    MAPS_DIR,
    ROBOT_RADIUS_M,
    OccupancyGrid,
    PolygonMap,
    builtin_map_names,
    covered_fraction,
    free_area_fraction,
    free_space_pieces,
    generate_map,
    inflated_obstacles,
    load_map,
    map_from_dict,
    map_to_dict,
    rasterise,
    save_map,
)

__all__ = [
    "BUILTIN_SEEDS", "FORMAT", "MAPS_DIR", "ROBOT_RADIUS_M", "OccupancyGrid", "PolygonMap", "builtin_map_names",
    "covered_fraction", "free_area_fraction", "free_space_pieces", "generate_map", "inflated_obstacles",
    "load_map", "map_from_dict", "map_to_dict", "rasterise", "save_map",
]
