"""Each extension point is one new module and one registration line: a task solver, an instance source, a
study kind and a file format of our own, each written into a temporary folder, registered with an
environment variable (the solver also through a packaging entry point) and run end to end through the
command line, without touching the package."""

import json
import os
import sqlite3
import subprocess
import sys
import textwrap

from cli_runner import assert_bad_input
from repo_paths import REPO

EXAMPLES = REPO / "examples"

SOLVER = '''
"""A task solver of our own: the proposed auction's routes under another name."""

from mrtpp.methods.auction import AuctionSolver


class EchoSolver:
    name = "echo"

    def solve(self, problem, **call):
        return AuctionSolver().solve(problem, **call)
'''

SOURCE = '''
"""An instance source of our own: tasks on a square lattice, robots on its left edge, straight-line lengths."""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem
from mrtpp.sources.base import SourcedProblem


def _lengths(a, b):
    return np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1))


@dataclass(frozen=True)
class Lattice:
    sizes: tuple[str, ...]
    spacing_m: float = 10.0
    options: ClassVar[frozenset[str]] = frozenset({"spacing_m"})

    @classmethod
    def from_table(cls, table, base, where):
        sizes = table["lattice"]
        if not all(isinstance(size, str) and size.count("x") == 1 for size in sizes):
            raise InputError(f"{where}: 'lattice' takes sizes such as 3x2 (side x robots)")
        return cls(tuple(sizes), float(table.get("spacing_m", 10.0)))

    @classmethod
    def from_dict(cls, data):
        return cls(tuple(data["lattice"]), data["spacing_m"])

    def to_dict(self):
        return {"lattice": list(self.sizes), "spacing_m": self.spacing_m}

    def cells(self, trials):
        return [(f"lattice-{size}", trial) for size in self.sizes for trial in range(trials)]

    def origin(self, instance):
        return "the lattice source"

    def validate(self, grid):
        pass

    def problem(self, instance, trial, grid, build):
        side, robots = (int(part) for part in instance.removeprefix("lattice-").split("x"))
        steps = np.arange(1, side + 1) * self.spacing_m
        tasks = np.array([(x, y) for x in steps for y in steps])
        depots = np.column_stack([np.zeros(robots), np.linspace(0.0, side * self.spacing_m, robots) + trial])
        C_rt = _lengths(depots, tasks)
        problem = Problem.from_matrices(f"{instance}-t{trial}", depots, tasks, C_rt, _lengths(tasks, tasks),
                                        C_rt.T.copy(), max_tasks=grid.max_tasks, max_distance=grid.max_distance_m,
                                        discount=grid.discount, distance_unit=grid.distance_unit_m)
        return SourcedProblem(problem, trial, 0.0, f"lattice:{problem.name}")
'''

STUDY = '''
"""A study kind of our own: it counts the letters of its items, one record per item."""

from pathlib import Path

from mrtpp.studies.common import study_store


class TallyStudy:
    kind = "tally"
    options = frozenset()
    record_keys = {"tally": ("item",)}

    def __init__(self, path, data):
        self.path = Path(path)
        self.name = self.path.stem
        self.items = tuple(data["items"])

    def cells(self):
        return list(self.items)

    def reproduce(self, options, ui):
        with study_store(self, options) as store:
            records = store.study_records(self.name, self.record_keys)
            for item in self.items:
                if records.find(kind="tally", item=item) is None:
                    records.add({"kind": "tally", "item": item, "letters": len(item)})
            written = self.report(store, options.folder(self.name), ui)
        ui.say("wrote " + ", ".join(str(path) for path in written))
        return 0

    def report(self, store, results_dir, ui):
        out = Path(results_dir) / f"{self.name}.md"
        out.write_text("".join(f"- {r['item']}: {r['letters']}\\n" for r in store.study_records(self.name).items))
        return [out]
'''

FORMAT = '''
"""A file format of our own: a first line '# points', then 'depot x y' and 'task x y' lines."""

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem
from mrtpp.sources.formats.read import FileFormat, first_line


def sniff(path, text):
    return first_line(text).strip() == "# points"


def read(path, text, *, max_tasks=None, max_distance=None):
    points = {"depot": [], "task": []}
    for number, line in enumerate(text.splitlines()[1:], start=2):
        words = line.split()
        if not words:
            continue
        if len(words) != 3 or words[0] not in points:
            raise InputError(f"{path}:{number}: expected 'depot x y' or 'task x y'")
        points[words[0]].append((float(words[1]), float(words[2])))
    depots, tasks = np.array(points["depot"]), np.array(points["task"])
    lengths = lambda a, b: np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1))
    C_rt = lengths(depots, tasks)
    return Problem.from_matrices(path.name.split(".")[0], depots, tasks, C_rt, lengths(tasks, tasks), C_rt.T.copy(),
                                 max_tasks=max_tasks or len(tasks), max_distance=max_distance, source=str(path))


POINTS_FILE = FileFormat("points", "a points file (first line '# points')", (".pts",),
                         frozenset({"max_tasks", "max_distance"}), sniff, read)
'''

POINTS = "# points\ndepot 0 0\ndepot 0 10\ntask 5 5\ntask 10 0\ntask 10 10\ntask 20 5\n"


def module(folder, name: str, text: str):
    """``text`` as module ``name`` in ``folder`` (which the commands get on their ``PYTHONPATH``)."""
    folder.mkdir(exist_ok=True)
    (folder / f"{name}.py").write_text(textwrap.dedent(text).lstrip())
    return folder


def mrtpp(cwd, *args, plugins, **variables):
    """``mrtpp ARGS`` in ``cwd`` with ``plugins`` importable and ``variables`` set in its environment."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugins), *filter(None, [os.environ.get("PYTHONPATH")])]),
           **variables}
    return subprocess.run([sys.executable, "-m", "mrtpp", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


def stored_runs(results):
    with sqlite3.connect(results / "runs.sqlite") as db:
        return sorted(db.execute("SELECT instance, trial, solver, status FROM runs"))


def grid_file(folder, groups: str, name: str = "mine") -> object:
    path = folder / f"{name}.toml"
    path.write_text(f'kind = "grid"\nname = "{name}"\ntrials = 2\ntime_limit_s = 30\nbudget_s = 1\n{groups}\n'
                    '[[solvers]]\nname = "auction"\n[[solvers]]\nname = "lrca"\n')
    return path


def test_a_solver_of_our_own_by_environment_and_by_entry_point(tmp_path):
    plugins = module(tmp_path / "plugins", "echo_solver", SOLVER)
    plan = mrtpp(tmp_path, "plan", "--problem", EXAMPLES / "problem.json", "--solver", "echo", "--out", "echo.json",
                 plugins=plugins, MRTPP_SOLVERS="echo=echo_solver:EchoSolver")
    assert plan.returncode == 0, plan.stderr
    document = json.loads((tmp_path / "echo.json").read_text())
    assert document["solver"] == "echo" and document["feasible"]

    info = plugins / "echo_plugin-0.1.dist-info"  # the same module, installed with an entry point instead
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: echo-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[mrtpp.solvers]\necho = echo_solver:EchoSolver\n")
    bench = mrtpp(tmp_path, "bench", "T8R2", "--trials", 1, "--solvers", "echo,auction", "--results", "results",
                  "--best-known", "bk.json", plugins=plugins)
    assert bench.returncode == 0, bench.stderr
    assert stored_runs(tmp_path / "results") == [("T8R2", 0, "auction", "ok"), ("T8R2", 0, "echo", "ok")]
    with sqlite3.connect(tmp_path / "results" / "runs.sqlite") as db:
        routes = dict(db.execute("SELECT solver, routes FROM runs"))
    assert routes["echo"] == routes["auction"]
    assert "| echo |" in (tmp_path / "results" / "bench-T8R2.md").read_text()


def test_an_instance_source_of_our_own_runs_a_grid_and_its_report(tmp_path):
    plugins = module(tmp_path / "plugins", "lattice_source", SOURCE)
    grid = grid_file(tmp_path, '[[groups]]\nname = "lattice"\nlattice = ["3x2", "4x3"]\nspacing_m = 5.0\n')
    variables = {"MRTPP_SOURCES": "lattice=lattice_source:Lattice"}
    run = mrtpp(tmp_path, "reproduce", grid, "--results", "results", "--best-known", "bk.json", plugins=plugins,
                **variables)
    assert run.returncode == 0, run.stderr
    assert stored_runs(tmp_path / "results") == [(f"lattice-{size}", trial, solver, "ok") for size in ("3x2", "4x3")
                                                 for trial in (0, 1) for solver in ("auction", "lrca")]
    table = tmp_path / "results" / "mine.md"
    assert "lattice-3x2" in table.read_text() and "lattice-4x3" in table.read_text()
    table.unlink()
    report = mrtpp(tmp_path, "report", "--results", "results", "--best-known", "bk.json", plugins=plugins,
                   **variables)
    assert report.returncode == 0, report.stderr
    assert "lattice-4x3" in table.read_text()  # rebuilt from the store, the source read back from it
    assert_bad_input(mrtpp(tmp_path, "report", "--results", "results", "--best-known", "bk.json", plugins=plugins),
                     "key 'lattice' of no registered instance source")
    bad = grid_file(tmp_path, '[[groups]]\nname = "g"\nlattice = ["3x2"]\nfamily = "clustered"\n', "bad")
    assert_bad_input(mrtpp(tmp_path, "reproduce", bad, plugins=plugins, **variables),
                     "'family' applies to 'instances'; this group has none")


def test_a_study_kind_of_our_own_keys_its_records_and_reports_from_the_store(tmp_path):
    plugins = module(tmp_path / "plugins", "tally_study", STUDY)
    scenario = tmp_path / "tally.toml"
    scenario.write_text('kind = "tally"\nitems = ["ab", "cde"]\n')
    variables = {"MRTPP_STUDIES": "tally=tally_study:TallyStudy"}
    run = mrtpp(tmp_path, "reproduce", scenario, "--results", "results", plugins=plugins, **variables)
    assert run.returncode == 0, run.stderr
    out = tmp_path / "results" / "tally.md"
    assert out.read_text() == "- ab: 2\n- cde: 3\n"
    with sqlite3.connect(tmp_path / "results" / "runs.sqlite") as db:
        assert sorted(db.execute("SELECT study, kind, key FROM records")) == [("tally", "tally", '["ab"]'),
                                                                             ("tally", "tally", '["cde"]')]
    out.unlink()
    report = mrtpp(tmp_path, "report", "--results", "results", plugins=plugins, **variables)
    assert report.returncode == 0, report.stderr
    assert "tally (tally): 2 records" in report.stdout and out.read_text() == "- ab: 2\n- cde: 3\n"
    assert_bad_input(mrtpp(tmp_path, "reproduce", scenario, "--trials", 2, plugins=plugins, **variables),
                     "--trials does not apply to study 'tally'")


def test_a_file_format_of_our_own_converts_plans_and_runs_in_a_grid(tmp_path):
    plugins = module(tmp_path / "plugins", "points_format", FORMAT)
    folder = tmp_path / "points"
    folder.mkdir()
    (folder / "square.pts").write_text(POINTS)
    variables = {"MRTPP_FORMATS": "points=points_format:POINTS_FILE"}
    convert = mrtpp(tmp_path, "convert", folder / "square.pts", "--max-tasks", 3, "--out", "square.json",
                    plugins=plugins, **variables)
    assert convert.returncode == 0, convert.stderr
    converted = json.loads((tmp_path / "square.json").read_text())
    assert converted["format"] == "mrtpp-problem/1" and len(converted["tasks"]) == 4
    assert converted["max_tasks"] in (3, [3, 3])
    assert_bad_input(mrtpp(tmp_path, "convert", folder / "square.pts", "--robots", 2, "--out", "x.json",
                           plugins=plugins, **variables),
                     "square.pts: robots cannot be given: points files take max_tasks, max_distance")
    plan = mrtpp(tmp_path, "plan", "--problem", folder / "square.pts", "--solver", "auction", plugins=plugins,
                 **variables)
    assert plan.returncode == 0, plan.stderr
    assert "auction on square" in plan.stdout and "feasible" in plan.stdout
    grid = grid_file(tmp_path, '[[groups]]\nname = "points"\nproblems = ["points/"]\nread = { max_tasks = 3 }\n')
    run = mrtpp(tmp_path, "reproduce", grid, "--results", "results", "--best-known", "bk.json", plugins=plugins,
                **variables)
    assert run.returncode == 0, run.stderr
    assert stored_runs(tmp_path / "results") == [("square", 0, "auction", "ok"), ("square", 0, "lrca", "ok")]
    report = mrtpp(tmp_path, "report", "--results", "results", "--best-known", "bk.json", plugins=plugins,
                   **variables)
    assert report.returncode == 0, report.stderr
    assert "square" in (tmp_path / "results" / "mine.md").read_text()
