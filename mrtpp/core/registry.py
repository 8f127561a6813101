"""Names of every path planner and task solver, resolved lazily to their classes.

Adding a method is one module and one line here (as ann-benchmarks' algorithm adapters). A solver or
planner of your own can also be plugged in without editing the package, through the environment:
``MRTPP_SOLVERS="mine=my_package.module:MySolver"`` (and ``MRTPP_PLANNERS`` likewise; several entries
separated by commas). ``mrtpp bench --solvers mine`` then runs it like any built-in solver. A plug-in
need not subclass the contracts' bases (:class:`mrtpp.core.solver.TaskSolverBase`,
:class:`mrtpp.planning.base.PathPlannerBase`): their ``declared`` helpers give it the defaults.

The registry is core: it names the method classes by string and imports them only when asked.
"""

from __future__ import annotations

import importlib
import os

from mrtpp.core.errors import InputError

PATH_PLANNERS: dict[str, str] = {
    "ovs": "mrtpp.methods.ovs:OVSPlanner",
    "exact": "mrtpp.baselines.paths.visgraph:VisibilityGraphPlanner",
    "astar": "mrtpp.baselines.paths.astar:AStarPlanner",
    "jps": "mrtpp.baselines.paths.jps:JPSPlanner",
    "rrtstar": "mrtpp.baselines.paths.rrt_star:RRTStarPlanner",
    "neural-astar": "mrtpp.baselines.paths.neural_astar.planner:NeuralAStarPlanner",
}

TASK_SOLVERS: dict[str, str] = {
    "auction": "mrtpp.methods.auction:AuctionSolver",
    "auction-ls": "mrtpp.methods.local_search:AuctionLSSolver",
    "auction-hgs": "mrtpp.methods.hgs:AuctionHGSSolver",
    "lrca": "mrtpp.baselines.tasks.lrca:LRCASolver",
    "cbba": "mrtpp.baselines.tasks.cbba:CBBASolver",
    "cbba-warped": "mrtpp.baselines.tasks.cbba:CBBAWarpedSolver",
    "ortools": "mrtpp.baselines.tasks.ortools_routing:ORToolsSolver",
    "ortools-minmax": "mrtpp.baselines.tasks.ortools_routing:ORToolsMinMaxSolver",
    "lkh3": "mrtpp.baselines.tasks.lkh3:LKH3Solver",
    "lkh3-minmax": "mrtpp.baselines.tasks.lkh3:LKH3MinMaxSolver",
    "pyvrp-minmax": "mrtpp.baselines.tasks.pyvrp_minmax:PyVRPMinMaxSolver",
    "milp-lkh3": "mrtpp.baselines.tasks.milp_lkh3:MILPLKH3Solver",
    "milp-lkh3-capacity": "mrtpp.baselines.tasks.milp_lkh3:MILPLKH3CapacitySolver",
    "optimal": "mrtpp.baselines.tasks.optimal:OptimalSolver",
}


def _plugins(variable: str) -> dict[str, str]:
    entries = {}
    for item in os.environ.get(variable, "").split(","):
        name, sep, target = item.strip().partition("=")
        if not item.strip():
            continue
        if not sep or ":" not in target:
            raise InputError(f"{variable}: entry '{item.strip()}' is not name=module:Class")
        entries[name.strip()] = target.strip()
    return entries


PATH_PLANNERS.update(_plugins("MRTPP_PLANNERS"))
TASK_SOLVERS.update(_plugins("MRTPP_SOLVERS"))


def _resolve(table: dict[str, str], kind: str, name: str):
    try:
        target = table[name]
    except KeyError:
        known = ", ".join(sorted(table))
        raise InputError(f"unknown {kind} '{name}' (known: {known})") from None
    module_name, _, attr = target.partition(":")
    try:
        return getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise InputError(f"{kind} '{name}': cannot load {target} ({err})") from None


def path_planner(name: str):
    """Return the planner class registered as ``name``."""
    return _resolve(PATH_PLANNERS, "path planner", name)


def task_solver(name: str):
    """Return the task-solver class registered as ``name``."""
    return _resolve(TASK_SOLVERS, "solver", name)
