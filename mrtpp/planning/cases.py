"""Start/goal query files (``mrtpp-path-cases/1``) for the path-planner experiments (Section V-A)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from mrtpp.core.errors import InputError
from mrtpp.maps import PolygonMap

CASES_FORMAT = "mrtpp-path-cases/1"
_KEYS = {"format", "map", "robot_radius", "clearance", "note", "cases"}


@dataclass(frozen=True)
class PathCases:
    """Query pairs in metres and the robot radius they were drawn for."""

    starts: np.ndarray
    goals: np.ndarray
    robot_radius_m: float


def load_path_cases(path: str | Path, pmap: PolygonMap) -> PathCases:
    """Read and check a cases file: every start and goal must be a finite point clear of the obstacles.

    A point closer to an obstacle than the collision offset (robot radius + 2 margins) is rejected, since
    no planner can leave it.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read path cases ({err})") from None
    if not isinstance(data, dict) or data.get("format") != CASES_FORMAT:
        raise InputError(f"{path}: not a {CASES_FORMAT} file")
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise InputError(f"{path}: unknown key '{unknown[0]}'")
    radius = data.get("robot_radius", 2.5)
    if not isinstance(radius, (int, float)) or not np.isfinite(radius) or radius <= 0:
        raise InputError(f"{path}: robot_radius must be a positive number")
    cases = data.get("cases")
    if not isinstance(cases, list) or not cases:
        raise InputError(f"{path}: 'cases' must be a non-empty list")
    points = np.empty((len(cases), 2, 2))
    for index, case in enumerate(cases):
        for slot, key in enumerate(("start", "goal")):
            try:
                point = np.asarray(case[key], dtype=np.float64)
            except (KeyError, TypeError, ValueError):
                raise InputError(f"{path}: case {index} has no numeric '{key}' [x, y]") from None
            if point.shape != (2,) or not np.isfinite(point).all():
                raise InputError(f"{path}: case {index} {key} must be a finite [x, y]")
            points[index, slot] = point
    _check_clear(path, pmap, points, float(radius))
    return PathCases(points[:, 0].copy(), points[:, 1].copy(), float(radius))


def _check_clear(path: Path, pmap: PolygonMap, points: np.ndarray, radius_m: float) -> None:
    margin_m = min(radius_m / 5.0, 1.2)
    offset_m = radius_m + 2.0 * margin_m
    xmin, ymin, xmax, ymax = pmap.bounds
    flat = points.reshape(-1, 2)
    outside = (flat[:, 0] < xmin) | (flat[:, 0] > xmax) | (flat[:, 1] < ymin) | (flat[:, 1] > ymax)
    tree = shapely.STRtree([shapely.Polygon(np.asarray(o)) for o in pmap.obstacles])
    hits = tree.query(shapely.points(flat), predicate="dwithin", distance=offset_m)
    bad = {}
    for point_index in np.flatnonzero(outside):
        bad.setdefault(int(point_index), f"is outside the map bounds {pmap.bounds}")
    for point_index, obstacle in zip(*hits):
        bad.setdefault(int(point_index), f"is inside or within {offset_m:g} m of obstacle {int(obstacle)}")
    if bad:
        first = min(bad)
        case, slot = divmod(first, 2)
        x, y = flat[first]
        raise InputError(f"{path}: case {case} {('start', 'goal')[slot]} ({x:g}, {y:g}) {bad[first]}")
