"""Names of every path planner and task solver, resolved lazily to their classes.

Adding a method is one module and one line here (as ann-benchmarks' algorithm adapters).
"""

from __future__ import annotations

import importlib

from mrtpp.errors import InputError

PATH_PLANNERS: dict[str, str] = {
    "ovs": "mrtpp.planning.ovs:OVSPlanner",
    "exact": "baselines.paths.visgraph:VisibilityGraphPlanner",
    "astar": "baselines.paths.astar:AStarPlanner",
    "jps": "baselines.paths.jps:JPSPlanner",
    "rrtstar": "baselines.paths.rrt_star:RRTStarPlanner",
}

TASK_SOLVERS: dict[str, str] = {
    "auction": "mrtpp.auction:AuctionSolver",
    "lrca": "baselines.tasks.lrca:LRCASolver",
}


def _resolve(table: dict[str, str], kind: str, name: str):
    try:
        target = table[name]
    except KeyError:
        known = ", ".join(sorted(table))
        raise InputError(f"unknown {kind} '{name}' (known: {known})") from None
    module_name, _, attr = target.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def path_planner(name: str):
    """Return the planner class registered as ``name``."""
    return _resolve(PATH_PLANNERS, "path planner", name)


def task_solver(name: str):
    """Return the task-solver class registered as ``name``."""
    return _resolve(TASK_SOLVERS, "solver", name)
