"""The path-planner contract shared by OVS (Section IV-A) and every path baseline.

A planner is built as ``Planner(polygon_map, robot_radius_m=2.5, **params)`` and answers ``plan(start,
goal)`` (:class:`PathPlanner`). What else it may offer is declared, never probed: every built-in planner
subclasses :class:`PathPlannerBase`, which holds the defaults, and :func:`declared` reads a feature of any
planner class or instance (a plug-in need not subclass the base).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Protocol, Sequence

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
    The optional features (:class:`PathPlannerBase`) are read with :func:`declared`.
    """

    name: str
    params: dict

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None: ...


class PathPlannerBase:
    """What every built-in path planner subclasses: the optional features, declared with their defaults.

    Class attributes:

    - ``time_limited`` (default ``False``): the constructor takes ``time_limit_ms``, a per-query limit past
      which ``plan`` returns ``None`` (the Fig. 3 experiment passes its limit).

    Per-query statistics of the last ``plan`` call (an instance sets them; ``None``: not measured):

    - ``last_expansions``: the nodes a node search expanded;
    - ``last_encoder_ms``: the part of the query a learned planner spent in its encoder.

    Batch forms (``None``: not offered; the cost matrices are then planned pair by pair with ``plan``):

    - ``plan_lengths(starts, goals)``: pairwise lengths, NaN on failure;
    - ``length_matrix(sources, targets, target_legs=None)`` with ``node_legs(points)``: all pairs at once.

    A plug-in (``MRTPP_PLANNERS``) need not subclass this: :func:`declared` applies the defaults.
    """

    name: ClassVar[str] = ""
    params: dict
    time_limited: ClassVar[bool] = False
    last_expansions: int | None = None
    last_encoder_ms: float | None = None
    plan_lengths: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    length_matrix: Callable[..., np.ndarray] | None = None
    node_legs: Callable[[np.ndarray], np.ndarray] | None = None

    def plan(self, start: Sequence[float], goal: Sequence[float]) -> Path | None:
        """A collision-free path from ``start`` to ``goal``, or ``None`` (see :class:`PathPlanner`)."""
        raise NotImplementedError(f"{type(self).__name__}.plan")


_FEATURES = ("time_limited", "last_expansions", "last_encoder_ms", "plan_lengths", "length_matrix", "node_legs")


def declared(planner: Any, feature: str) -> Any:
    """The optional ``feature`` (:class:`PathPlannerBase`) a planner class or instance declares, or its default.

    The one place a default is applied, for plug-ins that do not subclass :class:`PathPlannerBase`. A batch
    form comes back as the (bound) method, or ``None`` when the planner does not offer it.
    """
    if feature not in _FEATURES:
        raise ValueError(f"'{feature}' is not an optional feature of the planner contract "
                         f"(known: {', '.join(_FEATURES)})")
    return getattr(planner, feature, getattr(PathPlannerBase, feature))
