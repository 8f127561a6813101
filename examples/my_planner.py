"""An example path planner for mrtpp: the straight segment when it is free, else the exact planner.

docs/own-planner.md walks through this file. Run it beside the built-in planners without touching the
package (from the checkout)::

    MRTPP_PLANNERS="mine=my_planner:StraightOrExactPlanner" PYTHONPATH=examples \\
        mrtpp paths --map examples/map.json --cases examples/path-cases.json --planners mine,exact,ovs

A free straight segment is the shortest path there is, so the planner answers those queries with one
segment test and hands the others to the exact planner (``mrtpp/baselines/paths/visgraph.py``): its lengths
are the exact planner's. Everything a query needs is built in the constructor, which no clock sees
(building the exact planner's visibility graph on the first blocked query instead would put that
build inside the query's measured time). It judges
collisions with the model every planner shares (:class:`mrtpp.planning.collision.CollisionModel`:
obstacles offset by ``r + 2e``, ``e = min(r / 5, 1.2 m)``; touching counts as a collision).

It does not subclass :class:`mrtpp.planning.base.PathPlannerBase`: a plug-in need not, and
:func:`mrtpp.planning.base.declared` gives the features it leaves out their defaults (not time-limited,
no expansion counts). It offers the pairwise batch form ``plan_lengths``, which the cost-matrix builder
calls per block of sources instead of one ``plan`` per pair.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from mrtpp.core import registry
from mrtpp.planning.base import Path
from mrtpp.planning.collision import CollisionModel


class StraightOrExactPlanner:
    """Straight where the segment is free, the exact planner's path elsewhere (module docstring).

    Parameters
    ----------
    polygon_map : the :class:`mrtpp.maps.PolygonMap` to plan on.
    robot_radius_m : the robot's disc radius in metres.
    """

    name = "straight-or-exact"

    def __init__(self, polygon_map, robot_radius_m: float = 2.5) -> None:
        self.model = CollisionModel.from_map(polygon_map, robot_radius_m)
        self.params = {"robot_radius_m": float(robot_radius_m)}  # every setting that changes a path
        self.exact = registry.path_planner("exact")(polygon_map, robot_radius_m=robot_radius_m)

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """A shortest collision-free path from ``start`` to ``goal`` (metres), or ``None`` if there is none."""
        if not (self.model.point_free(start) and self.model.point_free(goal)):
            return None
        if self.model.segment_free(start, goal):
            return Path.from_points(np.array([start, goal], dtype=np.float64))
        return self.exact.plan(start, goal)

    def plan_lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """(N,) shortest lengths in metres of ``starts[k] -> goals[k]``; NaN where there is no path."""
        starts = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
        goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        lengths = np.full(len(starts), np.nan)
        ends_free = self.model.points_free(starts) & self.model.points_free(goals)
        straight = ends_free & self.model.segments_free(starts, goals)
        lengths[straight] = np.hypot(*(goals[straight] - starts[straight]).T)
        blocked = ends_free & ~straight
        if blocked.any():
            lengths[blocked] = self.exact.plan_lengths(starts[blocked], goals[blocked])
        return lengths
