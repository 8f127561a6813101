"""Every extension point's own entries: names of path planners, task solvers, study kinds, instance sources
and file formats, each a ``module:attr`` imported only when asked.

Adding one to the package is one module and one line here. One of your own needs no edit of the package:
an environment variable (``MRTPP_SOLVERS="mine=my_package.module:MySolver"``, likewise ``MRTPP_PLANNERS``,
``MRTPP_STUDIES``, ``MRTPP_SOURCES`` and ``MRTPP_FORMATS``; several entries separated by commas) or a
packaging entry point (groups ``mrtpp.solvers``, ``mrtpp.planners``, ``mrtpp.studies``, ``mrtpp.sources``,
``mrtpp.formats``), read when a name is first looked up (:mod:`mrtpp.core.plugins`). ``mrtpp bench
--solvers mine`` then runs it like any built-in solver. A plug-in need not subclass the contracts' bases
(:class:`mrtpp.core.solver.TaskSolverBase`, :class:`mrtpp.planning.base.PathPlannerBase`): their
``declared`` helpers give it the defaults.

The registry is core: it names the classes by string and imports them only when asked.
"""

from __future__ import annotations

from mrtpp.core.plugins import Registry

PATH_PLANNERS: dict[str, str] = {
    "ovs": "mrtpp.methods.ovs:OVSPlanner",
    "exact": "mrtpp.baselines.paths.visgraph:VisibilityGraphPlanner",
    "astar": "mrtpp.baselines.paths.astar:AStarPlanner",
    "jps": "mrtpp.baselines.paths.jps:JPSPlanner",
    "rrtstar": "mrtpp.baselines.paths.rrt_star:RRTStarPlanner",
    "neural-astar": "mrtpp.baselines.paths.neural_astar.planner:NeuralAStarPlanner",
}
"""Each path planner (:class:`mrtpp.planning.base.PathPlanner`)."""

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
"""Each task solver (:class:`mrtpp.core.solver.TaskSolver`)."""

STUDY_KINDS: dict[str, str] = {
    "grid": "mrtpp.studies.grid:GridStudy",
    "scaling": "mrtpp.studies.scaling:ScalingStudy",
    "anytime": "mrtpp.studies.anytime:AnytimeStudy",
    "paths": "mrtpp.studies.paths:PathsStudy",
}
"""Each study kind (a scenario file's ``kind``) and the class that runs it (:class:`mrtpp.core.study.Study`)."""

INSTANCE_SOURCES: dict[str, str] = {
    "instances": "mrtpp.sources.draws:Draws",
    "problems": "mrtpp.sources.files:ProblemFiles",
}
"""Each instance source (:class:`mrtpp.core.source.Source`), named by the key of a grid's ``[[groups]]``
entry that holds its instances; a group's sources are taken in this order."""

FILE_FORMATS: dict[str, str] = {
    "mrtpp-problem/1": "mrtpp.sources.formats.problem:PROBLEM_FILE",
    "mtsp": "mrtpp.sources.formats.mtsp:MTSP_FILE",
    "tsplib": "mrtpp.sources.formats.tsplib:TSPLIB_FILE",
}
"""Each instance file format (:class:`mrtpp.sources.formats.read.FileFormat`); a file is in the first
whose ``sniff`` accepts it, in this order."""

planners = Registry("path planner", PATH_PLANNERS, "MRTPP_PLANNERS", "mrtpp.planners")
solvers = Registry("solver", TASK_SOLVERS, "MRTPP_SOLVERS", "mrtpp.solvers")
studies = Registry("study kind", STUDY_KINDS, "MRTPP_STUDIES", "mrtpp.studies")
sources = Registry("instance source", INSTANCE_SOURCES, "MRTPP_SOURCES", "mrtpp.sources")
formats = Registry("file format", FILE_FORMATS, "MRTPP_FORMATS", "mrtpp.formats")


def path_planner(name: str):
    """Return the planner class registered as ``name``."""
    return planners.load(name)


def task_solver(name: str):
    """Return the task-solver class registered as ``name``."""
    return solvers.load(name)
