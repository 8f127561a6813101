"""Node instances (points and one distance matrix over them) and the MRTPP problem they give.

The TSPLIB and min-max mTSP files both describe ``n`` nodes, numbered 1 to ``n``, with a distance
between every ordered pair. :func:`problem_from_nodes` turns such an instance into a
:class:`~mrtpp.core.problem.Problem` (Section III): every robot starts at a depot node and returns to it;
the depot nodes are taken out, and every other node becomes a task. The three cost matrices are cut
from the node matrix: ``C_rt[i, j]`` from robot ``i``'s depot to task ``j``, ``C_t`` between tasks and
``C_tr[j, i]`` back to the depot. Lengths are in the file's own unit, which the problem calls metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral
from typing import Sequence

import numpy as np

from mrtpp.core.errors import InputError, shown
from mrtpp.core.problem import Problem


@dataclass(frozen=True)
class NodeInstance:
    """Nodes ``1..n`` of a file, before robots are placed.

    Attributes
    ----------
    name : the instance name the file gives.
    points : (n, 2) float64, each node's position (the file's coordinates or a stand-in for them).
    distances : (n, n) float64, the distance from node ``a + 1`` to node ``b + 1`` at ``[a, b]``; diagonal 0.
    salesmen : the number of robots the file names (the mTSP files do, TSPLIB files do not).
    source : names the file in error messages.
    """

    name: str
    points: np.ndarray
    distances: np.ndarray
    salesmen: int | None
    source: str


def _positive_int(value, source: str, item: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral) or value < 1:
        raise InputError(f"{source}: {item}: expected a positive integer, got {shown(value)}")
    return int(value)


def _node_id(value, n_nodes: int, source: str) -> int:
    """The 0-based index of the 1-based node id ``value``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Integral) or not 1 <= value <= n_nodes:
        raise InputError(f"{source}: depots: {shown(value)} is not a node id (the nodes are 1 to {n_nodes})")
    return int(value) - 1


def _depot_nodes(nodes: NodeInstance, robots: int | None, depots: int | Sequence[int] | None) -> list[int]:
    """Each robot's depot as a 0-based node index, from the options of :func:`problem_from_nodes`."""
    source, n_nodes = nodes.source, len(nodes.points)
    if isinstance(depots, (list, tuple, np.ndarray)):
        ids = [_node_id(value, n_nodes, source) for value in depots]
        if not ids:
            raise InputError(f"{source}: depots: expected one node id per robot, got none")
        if robots is not None and _positive_int(robots, source, "robots") != len(ids):
            raise InputError(f"{source}: depots: {len(ids)} depots for {robots} robots; give one per robot")
        return ids
    count = nodes.salesmen if robots is None else _positive_int(robots, source, "robots")
    if count is None:
        raise InputError(f"{source}: robots: the file does not say how many robots; give their number")
    depot = 0 if depots is None else _node_id(depots, n_nodes, source)
    return [depot] * count


def problem_from_nodes(nodes: NodeInstance, *, robots: int | None = None, depots: int | Sequence[int] | None = None,
                       max_tasks: int | Sequence[int] | None = None,
                       max_distance: float | Sequence[float] | None = None, discount: float | None = None,
                       distance_unit: float | None = None) -> Problem:
    """The MRTPP problem of ``nodes`` with robots at depot nodes (module docstring).

    Parameters
    ----------
    nodes : the node instance.
    robots : the number of robots; by default the file's own (``salesmen``), or one per entry of ``depots``.
    depots : where the robots start and end, as 1-based node ids. ``None``: every robot at node 1, the
        single depot of the min-max mTSP literature. One id: every robot there. A sequence: one id per
        robot (several robots may share one). Every depot node is taken out of the tasks.
    max_tasks : tasks per robot, one value or one per robot; by default the number of tasks (no limit).
    max_distance : length per robot, one value or one per robot; by default ``inf`` (no limit).
    discount, distance_unit : ``lambda`` and its length unit (equation (1)); by default those of
        :meth:`Problem.from_matrices <mrtpp.core.problem.Problem.from_matrices>`.

    Raises
    ------
    InputError
        One line naming the file: no robot count, a depot that is no node, depots and robots that do not
        match, no node left for a task, limits the problem rejects.
    """
    robot_nodes = _depot_nodes(nodes, robots, depots)
    is_depot = np.zeros(len(nodes.points), dtype=bool)
    is_depot[robot_nodes] = True
    task_nodes = np.flatnonzero(~is_depot)
    if len(task_nodes) == 0:
        raise InputError(f"{nodes.source}: no node is left for a task once the depots are taken out")
    robot_index = np.asarray(robot_nodes)
    distances = nodes.distances
    options = {"discount": discount, "distance_unit": distance_unit}
    return Problem.from_matrices(
        f"{nodes.name}-m{len(robot_nodes)}", nodes.points[robot_index], nodes.points[task_nodes],
        distances[np.ix_(robot_index, task_nodes)], distances[np.ix_(task_nodes, task_nodes)],
        distances[np.ix_(task_nodes, robot_index)],
        max_tasks=len(task_nodes) if max_tasks is None else max_tasks,
        max_distance=math.inf if max_distance is None else max_distance,
        source=nodes.source, **{key: value for key, value in options.items() if value is not None})
