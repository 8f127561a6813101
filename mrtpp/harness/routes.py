"""What a grid's route picture (``<grid>-routes.png``) shows, and the data it is drawn from.

The picture shows one stored run: :func:`picture_run` chooses it (the first instance of the grid's first
instance source that draws on the grid's map, declaring ``drawn``, :mod:`mrtpp.sources.base`; of the
first such source that declares ``spread_report``, a family other than the paper's, when there is one;
the preferred solver's run, else the first solver's with routes; the lowest trial).
:func:`plan_route_picture` draws that run's instance again and plans every leg of its routes with the
grid's planner: the :class:`RoutePicture` the report draws, stored with the runs
(:mod:`mrtpp.store.pictures`) so that the report itself plans nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrtpp.core import registry
from mrtpp.harness.config import BenchConfig, RunKey
from mrtpp.maps import load_map
from mrtpp.sources.base import Source, declared

PICTURE_SOLVER = "auction"
"""The solver whose routes the picture prefers."""


@dataclass(frozen=True)
class PictureRun:
    """The run a grid's route picture shows: the instance source it comes from and its stored row."""

    source: Source
    row: dict

    @property
    def key(self) -> RunKey:
        return RunKey.of(self.row)


@dataclass(frozen=True)
class RoutePicture:
    """What a route picture draws of one run, besides the map and the routes.

    Attributes
    ----------
    robots : (R, 2) float array, the depots in metres.
    tasks : (T, 2) float array, the tasks in metres.
    legs : per route, per leg, a (k, 2) float array of waypoints in metres: from the depot through each
        task in turn and back, as the grid's planner found them (a straight segment where it found none).
    """

    robots: np.ndarray
    tasks: np.ndarray
    legs: tuple[tuple[np.ndarray, ...], ...]


def picture_run(config: BenchConfig, rows: list[dict], solver: str = PICTURE_SOLVER) -> PictureRun | None:
    """The run the route picture of grid ``config`` shows, among ``rows`` (the grid's stored rows,
    :func:`mrtpp.harness.config.grid_rows`); ``None`` when no source of the grid draws on its map, or none
    of the first drawn instance's runs has routes."""
    drawn = [source for group in config.groups for source in group.sources
             if declared(source, "drawn") is not None and source.cells(1)]
    source = next((s for s in drawn if declared(s, "spread_report")), drawn[0] if drawn else None)
    if source is None:
        return None
    first = source.cells(1)[0][0]
    candidates = [r for r in rows if r["instance"] == first and r["routes"]]
    if not candidates:
        return None
    return PictureRun(source, min(candidates, key=lambda r: (r["solver"] != solver, r["trial"])))


def plan_route_picture(config: BenchConfig, run: PictureRun) -> RoutePicture:
    """The :class:`RoutePicture` of ``run``: its instance drawn again on the grid's map (its source's
    ``drawn``), every leg of its routes planned by the grid's planner (robot radius included)."""
    instance = declared(run.source, "drawn")(run.row["instance"], run.row["trial"], config)
    pmap = load_map(config.map)
    planner = registry.path_planner(config.planner)(pmap, robot_radius_m=config.robot_radius_m)
    legs = []
    for robot, route in enumerate(run.row["routes"]):
        depot = instance.robots[robot]
        stops = [depot] + [instance.tasks[j] for j in route] + [depot]
        paths = [planner.plan(a, b) for a, b in zip(stops[:-1], stops[1:])]
        legs.append(tuple(path.points if path is not None else np.array([a, b])
                          for path, a, b in zip(paths, stops[:-1], stops[1:])))
    return RoutePicture(instance.robots, instance.tasks, tuple(legs))
