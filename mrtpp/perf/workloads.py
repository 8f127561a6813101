"""The fixed workloads of ``mrtpp perf``: seeded, on the built-in large map, identical in quick and full runs.

- OVS and exact single queries on 200 seeded free start/goal pairs (milliseconds per query);
- the OVS cost matrices of a seeded T200R20 instance, one worker process (seconds per build);
- ``auction`` and ``lrca`` on seeded T200R20 and T500R50 instances whose matrices come from the exact
  planner, and ``auction-ls`` (default rounds) on the T500R50 one (milliseconds per solve);
- one whole benchmark run of ``auction`` on T200R20 through the harness (fork, warm-up, solve, pipe,
  evaluation, SQLite commit; milliseconds per run): its excess over the bare solve is the harness overhead.

Quality figures: the summed path lengths of both planners on the fixed pairs and the largest route of each
solver on each instance. All are deterministic, so any change is a change of behaviour.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from typing import Callable

import numpy as np

PERF_SEED = 20251214
N_PAIRS = 200
SOLVES_PER_SAMPLE = {("auction", "T200R20"): 60, ("lrca", "T200R20"): 30, ("auction", "T500R50"): 12,
                     ("lrca", "T500R50"): 6, ("auction-ls", "T500R50"): 2}
"""Solves timed together as one sample: about 50 ms each on the development machine, so that timer,
scheduler and garbage-collector noise stays small against the sample (a few ms samples spread by 20 to
40% between repetitions)."""
HARNESS_RUNS = 10


@dataclass
class Workload:
    """One metric: ``prepare`` once (untimed), ``run`` repeatedly (timed), ``quality`` after."""

    name: str
    unit: str
    prepare: Callable[[], None]
    run: Callable[[], object]
    quality: Callable[[], dict]
    quick_reps: int
    full_reps: int
    per: int = 1
    warm_up: bool = True  # run once untimed before measuring
    checked: bool = True  # False: reported only (its time is dominated by process start-up and disk writes)


def _free_pairs(model, pmap, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = pmap.task_area
    points = np.empty((0, 2))
    while len(points) < 2 * n:
        candidates = np.column_stack([rng.uniform(xmin, xmax, 4 * n), rng.uniform(ymin, ymax, 4 * n)])
        points = np.vstack([points, candidates[model.points_free(candidates)]])
    return points[:n], points[n:2 * n]


def perf_problem(spec: str = "T200R20", workers: int | None = None, pmap=None):
    """The perf instance ``spec`` (seed :data:`PERF_SEED`, the built-in large map or ``pmap``) as a
    :class:`~mrtpp.core.problem.Problem` with exact matrices built by ``workers`` processes (default: every core).

    ``mrtpp perf --inflation`` solves the T200R20 one; the workloads build theirs with one worker (the same
    matrices).
    """
    from mrtpp.sources.costs import build_cost_matrices
    from mrtpp.maps import load_map
    from mrtpp.core.problem import Problem
    from mrtpp.sources.scenario import draw_instance

    pmap = load_map("large") if pmap is None else pmap
    instance = draw_instance(pmap, spec, PERF_SEED)
    matrices = build_cost_matrices(pmap, instance, "exact", workers=workers or os.cpu_count() or 1, cache_dir=None)
    return Problem.from_matrices(spec, instance.robots, instance.tasks, matrices.C_rt, matrices.C_t, matrices.C_tr,
                                 map=pmap.name)


def workloads() -> list[Workload]:
    """Every workload, in measuring order (each prepares its own inputs lazily)."""
    from mrtpp.baselines.paths.visgraph import VisibilityGraphPlanner
    from mrtpp.harness.config import BenchConfig, Group, SolverEntry
    from mrtpp.harness.executors import LocalExecutor
    from mrtpp.experiments.grid import Job, make_row
    from mrtpp.store.results import ResultsStore
    from mrtpp.sources.costs import build_cost_matrices
    from mrtpp.maps import load_map
    from mrtpp.planning.collision import CollisionModel
    from mrtpp.methods.ovs import OVSPlanner
    from mrtpp.core.problem import Problem, Solution, evaluate
    from mrtpp.core.registry import task_solver
    from mrtpp.core.stopping import StoppingRule
    from mrtpp.sources.scenario import draw_instance

    pmap = load_map("large")
    model = CollisionModel.from_map(pmap)
    starts, goals = _free_pairs(model, pmap, N_PAIRS, PERF_SEED)
    state: dict = {}

    def query_load(name: str, planner_cls) -> Workload:
        def prepare():
            state[name] = planner_cls(pmap)

        def run():
            planner = state[name]
            return [planner.plan(s, g) for s, g in zip(starts, goals)]

        def quality():
            paths = run()
            return {f"{name}_length_sum_m": round(float(sum(p.length_m for p in paths if p is not None)), 6),
                    f"{name}_failures": sum(p is None for p in paths)}

        return Workload(f"{name}_query_large", "ms", prepare, run, quality, 9, 25, per=N_PAIRS)

    matrix_instance = draw_instance(pmap, "T200R20", PERF_SEED)

    def matrix_prepare():  # compiles the batch kernels on a tiny instance, so no timed run pays for it
        build_cost_matrices(pmap, draw_instance(pmap, "T5R2", PERF_SEED), "ovs", workers=1, cache_dir=None)

    def matrix_run():
        return build_cost_matrices(pmap, matrix_instance, "ovs", workers=1, cache_dir=None)

    def problem_for(spec: str) -> Problem:
        if spec not in state:
            state[spec] = perf_problem(spec, workers=1, pmap=pmap)
        return state[spec]

    def solver_load(solver: str, spec: str) -> Workload:
        key = solver.replace("-", "_")

        def solve_once():
            return task_solver(solver)().solve(problem_for(spec), stop=StoppingRule(600.0), seed=0)

        def run():
            for _ in range(SOLVES_PER_SAMPLE[solver, spec]):
                solution = solve_once()
            return solution

        def quality():
            evaluation = evaluate(problem_for(spec), Solution(solve_once().routes))
            return {f"{key}_{spec}_largest_m": round(evaluation.max_distance_m, 6)}

        return Workload(f"{key}_{spec}", "ms", lambda: problem_for(spec), run, quality, 15, 45,
                        per=SOLVES_PER_SAMPLE[solver, spec])

    def harness_run():
        """``HARNESS_RUNS`` auction solves of T200R20 through the benchmark harness, one worker."""
        problem = problem_for("T200R20")
        config = BenchConfig(name="perf", groups=(Group.of("", instances=["T200R20"]),),
                             solvers=(SolverEntry("auction", "auction"),), trials=HARNESS_RUNS)
        jobs = [Job(group="", instance="T200R20", trial=trial, seed=PERF_SEED, solver_seed=trial,
                    entry=config.solvers[0], settings={}, config_hash="perf", problem=problem, matrix_time_s=0.0,
                    lower_bound_m=0.0, problem_hash="perf", instance_label="perf") for trial in range(HARNESS_RUNS)]
        with tempfile.TemporaryDirectory() as folder, ResultsStore(folder) as store:
            LocalExecutor(1).run(jobs, config, lambda job, outcome: store.add(make_row(job, outcome, config)))

    loads = [query_load("ovs", OVSPlanner), query_load("exact", VisibilityGraphPlanner),
             Workload("ovs_matrix_T200R20", "s", matrix_prepare, matrix_run, lambda: {}, 3, 7, warm_up=False)]
    for spec in ("T200R20", "T500R50"):
        loads += [solver_load("auction", spec), solver_load("lrca", spec)]
    loads.append(solver_load("auction-ls", "T500R50"))
    loads.append(Workload("harness_auction_T200R20", "ms", lambda: problem_for("T200R20"), harness_run,
                          lambda: {}, 5, 11, per=HARNESS_RUNS, checked=False))
    return loads
