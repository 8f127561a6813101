"""The workloads of ``mrtpp perf --large``: the auction, LRCA and the exact matrices past the paper's sizes.

Ten tasks per robot on the built-in large map (seed :data:`PERF_SEED`), as in the scaling study:

- ``exact_matrix_T2000R200`` and ``exact_matrix_T5000R500``: the exact planner's three matrices, two
  processes (seconds per build); quality: a digest of the lengths rounded to a micrometre, so equal
  digests mean the same lengths;
- ``auction_T1000R100`` to ``auction_T5000R500`` and ``lrca_T5000R500`` on those exact matrices
  (seconds per solve); quality: the largest route and a digest of the routes, so equal digests mean the
  same routes. Three sizes give the growth exponent of the solve time.

The worker of each tree loads this file by its path from the tree that runs ``mrtpp perf`` (not from the
tree under test), and the file uses only what every revision since the perf check has
(``build_cost_matrices``, ``draw_instance``, ``Problem.from_matrices``, ``task_solver``), so a revision
older than these workloads is timed on the same work. Each tree builds its problems with its own code.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

PERF_SEED = 20251214
MATRIX_WORKERS = 2
"""Processes of every exact build: both cores of the development machine."""
SOLVER_SIZES = {"auction": ("T1000R100", "T2000R200", "T5000R500"), "lrca": ("T5000R500",)}
MATRIX_SIZES = ("T2000R200", "T5000R500")


def _workload_class():
    """The tree's ``Workload`` (``mrtpp.perf.workloads``, or ``mrtpp.perf_workloads`` before the perf package)."""
    try:
        from mrtpp.perf.workloads import Workload
    except ImportError:
        from mrtpp.perf_workloads import Workload
    return Workload


def _tree_api() -> tuple:
    """What the workloads use, from the tree under test: its modules in one package (``mrtpp.core``,
    ``mrtpp.sources``) or, in revisions before that layout, at the package root."""
    from mrtpp.maps import load_map

    try:
        from mrtpp.core.problem import Problem, Solution, evaluate
        from mrtpp.core.registry import task_solver
        from mrtpp.sources.costs import build_cost_matrices
        from mrtpp.sources.scenario import draw_instance
    except ImportError:
        from mrtpp.costs import build_cost_matrices
        from mrtpp.problem import Problem, Solution, evaluate
        from mrtpp.registry import task_solver
        from mrtpp.scenario import draw_instance
    return build_cost_matrices, load_map, Problem, Solution, evaluate, task_solver, draw_instance


def _digest(values) -> str:
    return hashlib.sha256(json.dumps(values).encode()).hexdigest()[:16]


def workloads() -> list:
    """Every large workload, in measuring order (each prepares its inputs lazily, in the tree under test)."""
    build_cost_matrices, load_map, Problem, Solution, evaluate, task_solver, draw_instance = _tree_api()
    Workload = _workload_class()
    pmap = load_map("large")
    state: dict = {}

    def build(spec: str):
        return build_cost_matrices(pmap, draw_instance(pmap, spec, PERF_SEED), "exact", workers=MATRIX_WORKERS,
                                   cache_dir=None)

    def problem_for(spec: str):
        if spec not in state:
            matrices = build(spec)
            instance = draw_instance(pmap, spec, PERF_SEED)
            state[spec] = Problem.from_matrices(spec, instance.robots, instance.tasks, matrices.C_rt, matrices.C_t,
                                                matrices.C_tr, map=pmap.name)
        return state[spec]

    def matrix_load(spec: str):
        def prepare():  # compiles the kernels on a tiny instance, so no timed build pays for it
            build_cost_matrices(pmap, draw_instance(pmap, "T5R2", PERF_SEED), "exact", workers=1, cache_dir=None)

        def quality():
            matrices = build(spec)
            rounded = [np.round(np.asarray(m, dtype=float), 6) for m in (matrices.C_rt, matrices.C_t, matrices.C_tr)]
            return {f"exact_matrix_{spec}_digest": "-".join(hashlib.sha256(m.tobytes()).hexdigest()[:16]
                                                            for m in rounded)}

        return Workload(f"exact_matrix_{spec}", "s", prepare, lambda: build(spec), quality, 3, 5, warm_up=False)

    def solver_load(solver: str, spec: str):
        key = solver.replace("-", "_")

        def solve_once():
            return task_solver(solver)().solve(problem_for(spec))  # the defaults: no limit, seed 0, in every tree

        def quality():
            routes = [list(map(int, route)) for route in solve_once().routes]
            evaluation = evaluate(problem_for(spec), Solution(routes))
            return {f"{key}_{spec}_largest_m": round(evaluation.max_distance_m, 6),
                    f"{key}_{spec}_routes_digest": _digest(routes)}

        return Workload(f"{key}_{spec}", "s", lambda: problem_for(spec), solve_once, quality, 3, 7)

    loads = [matrix_load(spec) for spec in MATRIX_SIZES]
    for solver, sizes in SOLVER_SIZES.items():
        loads += [solver_load(solver, spec) for spec in sizes]
    return loads
