"""``mrtpp matrix``: one instance's three cost matrices, built with any planner, written as an
``mrtpp-problem/1`` file (``.json``: what ``mrtpp plan`` and a grid's ``problems`` read) or as the points
and matrices alone (``.npz``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp.core import registry
from mrtpp.sources.costs import CostMatrices, build_cost_matrices
from mrtpp.core.errors import InputError
from mrtpp.sources.formats import write_problem
from mrtpp.maps import PolygonMap, load_map
from mrtpp.core.problem import Problem
from mrtpp.sources.scenario import Instance, draw_instance, load_instance

OUTPUT_SUFFIXES = (".json", ".npz")
"""What ``--out`` may end in: a problem file, or the matrices file."""
DEFAULT_FOLDER = Path("results/problems")
"""Where ``mrtpp matrix`` writes its problem file unless ``--out`` names one."""
DISCOUNT = 0.95
"""The reward discount of the problem file (Table I's, per km)."""
DISTANCE_UNIT_M = 1000.0


@dataclass
class MatrixJob:
    """The checked inputs of one ``mrtpp matrix`` call: map, instance, planner, how legs come back, the
    problem's limits and the output file."""

    pmap: PolygonMap
    instance: Instance
    planner: str
    seed: int
    robot_radius_m: float
    return_legs: str
    max_tasks: int
    max_distance_m: float
    out_file: Path
    drawn: bool
    """The instance was drawn from a spec with ``seed`` (not read from a file)."""

    @property
    def label(self) -> str:
        return f"{self.planner} matrix {self.instance.name}"

    @property
    def problem_name(self) -> str:
        """The instance's name, with its seed for a draw (``T200R20-s0``)."""
        return f"{self.instance.name}-s{self.seed}" if self.drawn else self.instance.name

    def build(self, *, workers: int | None, cache_dir: Path | None, scheduler: str | None,
              progress: Callable[[int, int], None] | None = None) -> CostMatrices:
        """The matrices (:func:`mrtpp.sources.costs.build_cost_matrices`), from the cache when they are in it."""
        return build_cost_matrices(self.pmap, self.instance, self.planner, robot_radius_m=self.robot_radius_m,
                                   workers=workers, return_legs=self.return_legs, cache_dir=cache_dir,
                                   progress=progress, scheduler=scheduler)

    def problem(self, matrices: CostMatrices) -> Problem:
        """The ``mrtpp-problem/1`` problem of the instance: its points, matrices and the job's limits."""
        instance = self.instance
        return Problem.from_matrices(self.problem_name, instance.robots, instance.tasks, matrices.C_rt, matrices.C_t,
                                     matrices.C_tr, max_tasks=self.max_tasks, max_distance=self.max_distance_m,
                                     discount=DISCOUNT, distance_unit=DISTANCE_UNIT_M, map=self.pmap.name)

    def save(self, matrices: CostMatrices) -> Path:
        """The output file (its folder made if needed): the problem (``.json``), or the points, matrices and
        what made them (``.npz``)."""
        out_file = self.out_file
        out_file.parent.mkdir(parents=True, exist_ok=True)
        if out_file.suffix == ".json":
            return write_problem(self.problem(matrices), out_file)
        instance = self.instance
        np.savez(out_file, robots=instance.robots, tasks=instance.tasks, C_rt=matrices.C_rt, C_t=matrices.C_t,
                 C_tr=matrices.C_tr, planner=self.planner, map=self.pmap.name, seed=self.seed,
                 build_time_s=matrices.build_time_s)
        return out_file

    def summary(self, matrices: CostMatrices, out_file: str | Path) -> str:
        """One line: the pairs, where they came from, how fast they were built, and the file."""
        source = "cache (built earlier in" if matrices.cached else "built in"
        closing = ")" if matrices.cached else ""
        return (f"{self.instance.name} seed {self.seed} on {self.pmap.name}: {matrices.n_pairs} ordered pairs, "
                f"{source} {matrices.build_time_s:.2f} s{closing}, "
                f"{matrices.n_pairs / matrices.build_time_s:,.0f} pairs/s -> {out_file}")


def matrix_job(map_spec: str, instance_spec: str, *, seed: int, planner: str, robot_radius_m: float,
               compat: str | None, max_tasks: int = 15, max_distance_m: float = 15000.0,
               out_file: str | Path | None = None) -> MatrixJob:
    """Check the options and read or draw the instance: an ``mrtpp-instance/1`` file (``.json``) or a spec.

    ``compat="reference"`` returns the legs as the released code takes them (the reverse of the
    depot-to-task paths). ``out_file`` ends in ``.json`` (a problem file with the limits ``max_tasks`` and
    ``max_distance_m``) or ``.npz`` (the matrices); ``None``: the problem file
    ``results/problems/<map>-<problem name>-<planner>.json``.

    Raises
    ------
    InputError
        A compat mode other than ``default`` or ``reference``, an unknown planner, an unreadable map or
        instance file, a bad spec or a map that cannot hold it, an output that is neither ``.json`` nor
        ``.npz``, limits that are not positive, or robots that cannot take every task.
    """
    if compat not in (None, "reference", "default"):
        raise InputError(f"--compat '{compat}': expected 'reference' or 'default'")
    if out_file is not None and Path(out_file).suffix not in OUTPUT_SUFFIXES:
        raise InputError(f"--out {out_file}: expected a .json problem file or a .npz matrices file")
    if max_tasks < 1 or not max_distance_m > 0 or not robot_radius_m > 0:
        raise InputError("--max-tasks must be at least 1, --max-distance and --robot-radius positive")
    registry.path_planner(planner)
    pmap = load_map(map_spec)
    drawn = not instance_spec.endswith(".json")
    if drawn:
        instance = draw_instance(pmap, instance_spec, seed, robot_radius_m=robot_radius_m)
    else:
        instance = load_instance(instance_spec)
    return_legs = "reversed" if compat == "reference" else "planned"
    job = MatrixJob(pmap, instance, planner, seed, robot_radius_m, return_legs, max_tasks, max_distance_m,
                    Path(out_file) if out_file is not None else Path(), drawn)
    if out_file is None:
        legs = "-reference" if compat == "reference" else ""
        job.out_file = DEFAULT_FOLDER / f"{pmap.name}-{job.problem_name}-{planner}{legs}.json"
    if job.out_file.suffix == ".json" and len(instance.robots) * max_tasks < len(instance.tasks):
        raise InputError(f"{instance.name}: {len(instance.robots)} robots x --max-tasks {max_tasks} cannot take "
                         f"{len(instance.tasks)} tasks")
    return job
