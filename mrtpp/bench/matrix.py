"""``mrtpp matrix``: one instance's three cost matrices, built with any planner, written as an ``.npz`` file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from mrtpp import registry
from mrtpp.costs import CostMatrices, build_cost_matrices
from mrtpp.errors import InputError
from mrtpp.maps import PolygonMap, load_map
from mrtpp.scenario import Instance, draw_instance, load_instance


@dataclass
class MatrixJob:
    """The checked inputs of one ``mrtpp matrix`` call: map, instance, planner, and how legs come back."""

    pmap: PolygonMap
    instance: Instance
    planner: str
    seed: int
    robot_radius_m: float
    return_legs: str

    @property
    def label(self) -> str:
        return f"{self.planner} matrix {self.instance.name}"

    def build(self, *, workers: int | None, cache_dir: Path | None, scheduler: str | None,
              progress: Callable[[int, int], None] | None = None) -> CostMatrices:
        """The matrices (:func:`mrtpp.costs.build_cost_matrices`), from the cache when they are in it."""
        return build_cost_matrices(self.pmap, self.instance, self.planner, robot_radius_m=self.robot_radius_m,
                                   workers=workers, return_legs=self.return_legs, cache_dir=cache_dir,
                                   progress=progress, scheduler=scheduler)

    def save(self, out_file: str | Path, matrices: CostMatrices) -> Path:
        """Points, matrices and what made them, as one ``.npz`` file (its folder made if needed)."""
        out_file = Path(out_file)
        out_file.parent.mkdir(parents=True, exist_ok=True)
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
               compat: str | None) -> MatrixJob:
    """Check the options and read or draw the instance: an ``mrtpp-instance/1`` file (``.json``) or a spec.

    ``compat="reference"`` returns the legs as the released code takes them (the reverse of the
    depot-to-task paths).

    Raises
    ------
    InputError
        A compat mode other than ``default`` or ``reference``, an unknown planner, an unreadable map or
        instance file, a bad spec or a map that cannot hold it.
    """
    if compat not in (None, "reference", "default"):
        raise InputError(f"--compat '{compat}': expected 'reference' or 'default'")
    registry.path_planner(planner)
    pmap = load_map(map_spec)
    if instance_spec.endswith(".json"):
        instance = load_instance(instance_spec)
    else:
        instance = draw_instance(pmap, instance_spec, seed, robot_radius_m=robot_radius_m)
    return MatrixJob(pmap, instance, planner, seed, robot_radius_m, "reversed" if compat == "reference" else "planned")
