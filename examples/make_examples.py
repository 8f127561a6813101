"""Write the example files of docs/formats.md with mrtpp's own code: one small problem in every format.

Run from the checkout (the grid scenario names its map relative to the current folder)::

    .venv/bin/python examples/make_examples.py

It writes, in ``examples/``:

- ``map.json`` (``mrtpp-map/1``): a 100 x 60 m workspace with four obstacles, written by ``save_map``,
  and ``map.png``, its picture by ``mrtpp maps show``;
- ``instance.json`` (``mrtpp-instance/1``): 3 depots and 8 tasks, the map's ``T8R3`` trial-0 draw
  (``draw_instance`` with the seed a grid derives for it);
- ``problem.json`` (``mrtpp-problem/1``): that instance with its exact cost matrices and the limits of
  ``grid.toml`` (4 tasks and 300 m per robot), as ``mrtpp matrix --out FILE.json`` writes it, laid out
  with one matrix row per line;
- ``matrices.npz``: the same matrices, as ``mrtpp matrix --out FILE.npz`` writes them;
- ``solution.json`` (``mrtpp-solution/1``): the auction's answer, as ``mrtpp plan --out`` writes it;
- ``path-cases.json`` (``mrtpp-path-cases/1``): 5 seeded start/goal pairs with their optimum lengths;
- ``runs.sqlite`` and ``best-known.json``: the store and registry of ``mrtpp reproduce examples/grid.toml``.

tests/test_examples.py reads every file back with the project's readers and checks that the map,
instance, problem and path cases are what this script writes.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from mrtpp.experiments.paths import draw_pairs
from mrtpp.harness.plan import plan_problem
from mrtpp.maps import load_map, map_from_dict, save_map
from mrtpp.planning.cases import CASES_FORMAT
from mrtpp.core.problem import Problem, load_problem, problem_to_dict
from mrtpp.core.registry import path_planner
from mrtpp.sources.scenario import INSTANCE_FORMAT, Instance, derive_seed, draw_instance

EXAMPLES = Path(__file__).resolve().parent
ROBOT_RADIUS_M = 0.5
SPEC = "T8R3"
MAX_TASKS = 4
MAX_DISTANCE_M = 300.0
PATH_CASES = 5

MAP = {
    "format": "mrtpp-map/1", "name": "example",
    "bounds": [0.0, 0.0, 100.0, 60.0],
    "task_area": [0.0, 0.0, 84.0, 60.0],
    "depot_area": [88.0, 5.0, 98.0, 55.0],
    "obstacles": [
        [[20.0, 10.0], [28.0, 10.0], [28.0, 45.0], [20.0, 45.0]],
        [[45.0, 30.0], [60.0, 50.0], [40.0, 52.0]],
        [[55.0, 5.0], [70.0, 5.0], [70.0, 20.0], [55.0, 20.0]],
        [[75.0, 30.0], [82.0, 30.0], [82.0, 50.0], [78.0, 50.0], [78.0, 34.0], [75.0, 34.0]],
    ],
}


def json_text(document: dict) -> str:
    """``document`` as indented JSON with every innermost list of numbers (a point) on one line."""
    text = json.dumps(document, indent=1)
    return re.sub(r"\[([^\[\]{}\"]*)\]", lambda m: "[" + ", ".join(n.strip() for n in m[1].split(",")) + "]",
                  text) + "\n"


def instance_document(instance: Instance) -> dict:
    """The ``mrtpp-instance/1`` document of a drawn instance (``load_instance`` reads it back)."""
    return {"format": INSTANCE_FORMAT, "name": instance.name, "map": instance.map_name, "seed": instance.seed,
            "robots": instance.robots.tolist(), "tasks": instance.tasks.tolist()}


def problem_text(problem: Problem) -> str:
    """``problem_to_dict`` as JSON with one matrix row per line (any layout of the same JSON reads the same)."""
    document = problem_to_dict(problem)
    costs = document.pop("costs")
    head = ",\n ".join(f"{json.dumps(key)}: {json.dumps(value)}" for key, value in document.items())
    blocks = [f'  {json.dumps(key)}: [\n' + ",\n".join(f"   {json.dumps(row)}" for row in rows) + "]"
              for key, rows in costs.items()]
    return "{" + head + ',\n "costs": {\n' + ",\n".join(blocks) + "}}\n"


def path_cases_document(pmap, count: int, seed: int) -> dict:
    """Seeded connected pairs in the map's free task area, as the Fig. 3 experiment draws them."""
    exact = path_planner("exact")(pmap, robot_radius_m=ROBOT_RADIUS_M)
    starts, goals, optimum = draw_pairs(pmap, exact.model, exact, count, seed, "example")
    return {"format": CASES_FORMAT, "map": "examples/map.json", "robot_radius": ROBOT_RADIUS_M,
            "note": "example pairs; optimum_m from 'exact'",
            "cases": [{"start": s.tolist(), "goal": g.tolist(), "optimum_m": float(o)}
                      for s, g, o in zip(starts, goals, optimum)]}


def mrtpp(scratch: Path, *arguments) -> None:
    """Run an ``mrtpp`` command in the folder ``scratch`` (its cost-matrix cache lands there)."""
    subprocess.run([sys.executable, "-m", "mrtpp", *map(str, arguments)], check=True, cwd=scratch,
                   stdout=subprocess.DEVNULL)


def write_files(folder: Path) -> None:
    """Every example file but the solution, the store and the registry (all deterministic), into ``folder``."""
    pmap = map_from_dict(MAP, "examples/make_examples.py")
    save_map(pmap, folder / "map.json")
    pmap = load_map(folder / "map.json")
    instance = draw_instance(pmap, SPEC, derive_seed(pmap.name, SPEC, 0), robot_radius_m=ROBOT_RADIUS_M)
    (folder / "instance.json").write_text(json_text(instance_document(instance)))
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        for out in (scratch / "problem.json", folder / "matrices.npz"):
            mrtpp(scratch, "matrix", "--map", folder / "map.json", "--instance", folder / "instance.json",
                  "--planner", "exact", "--robot-radius", ROBOT_RADIUS_M, "--max-tasks", MAX_TASKS,
                  "--max-distance", MAX_DISTANCE_M, "--out", out)
        (folder / "problem.json").write_text(problem_text(load_problem(scratch / "problem.json")))
    (folder / "path-cases.json").write_text(json_text(path_cases_document(pmap, PATH_CASES, seed=0)))


def write_runs(folder: Path) -> None:
    """The map's picture, the solution (``mrtpp plan``'s document), the store and the registry of the example grid."""
    with tempfile.TemporaryDirectory() as scratch:
        mrtpp(Path(scratch), "maps", "show", folder / "map.json", "--robot-radius", ROBOT_RADIUS_M,
              "--out", folder / "map.png")
    plan_problem(folder / "problem.json", "auction").write(folder / "solution.json")
    with tempfile.TemporaryDirectory() as scratch:
        results = Path(scratch) / "results"
        command = [sys.executable, "-m", "mrtpp", "reproduce", "examples/grid.toml", "--results", str(results),
                   "--best-known", str(results / "best-known.json")]
        subprocess.run(command, check=True, cwd=folder.parent, stdout=subprocess.DEVNULL)
        shutil.copyfile(results / "runs.sqlite", folder / "runs.sqlite")
        shutil.copyfile(results / "best-known.json", folder / "best-known.json")


if __name__ == "__main__":
    write_files(EXAMPLES)
    write_runs(EXAMPLES)
    print(f"wrote the example files in {EXAMPLES}")
