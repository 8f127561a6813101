"""The path-planner protocol shared by OVS (Section IV-A) and every path baseline."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np


@dataclass(frozen=True)
class Path:
    """A collision-free polyline from start to goal.

    Attributes
    ----------
    points : (k, 2) float array of waypoints in metres, start first, goal last.
    length_m : sum of the segment lengths in metres.
    """

    points: np.ndarray
    length_m: float

    @staticmethod
    def from_points(points: np.ndarray) -> "Path":
        """Build a path from its waypoints, computing the length."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) if len(pts) > 1 else 0.0
        return Path(pts, length)


class PathPlanner(Protocol):
    """A single-query path planner over a :class:`mrtpp.maps.PolygonMap`.

    Planners are constructed as ``Planner(polygon_map, robot_radius_m=2.5, **params)``; ``params``
    holds every setting that changes the output (it goes into the cost-matrix cache key).
    ``plan`` returns ``None`` when no path is found (unreachable, iteration cap, time limit).
    """

    name: str
    params: dict

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None: ...
