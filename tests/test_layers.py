"""The layers of docs/architecture.md hold: no module imports a layer above its own, no package cycles.

Every module under ``mrtpp/`` is parsed (``ast``, nothing is imported) and every
import it makes is checked, at the top of the file or inside a function. The layers, lowest first:

core <- solvers <- experiments <- tools <- cli

Each folder of the package is in one layer (:data:`LAYERS`).

A module may import its own layer and the layers below. Within a layer, the packages (the rows of
:data:`LAYERS`) form no cycle, and the rules of :data:`FORBIDDEN` and :data:`METHOD_REUSE` (which are
about imports within one layer) hold. A failure names ``file:line`` of each offending import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ORDER = ("core", "solvers", "experiments", "tools", "cli")

LAYERS: dict[str, str] = {
    "mrtpp": "core",  # the package itself (its __version__)
    "mrtpp.core.*": "core",  # the model, the contracts, the registries
    "mrtpp.maps.*": "core",  # polygon maps, geometry kernels, occupancy grids
    "mrtpp.planning.*": "core",  # the planner contract, collision model, smoothing, audit, query files
    "mrtpp.sources.*": "core",  # instance sources: draws, families, file formats, cost matrices
    "mrtpp.methods.*": "solvers",  # our methods: OVS, the auction and what is built on it
    "mrtpp.baselines.*": "solvers",  # every method they are compared with
    "mrtpp.harness.*": "experiments",  # grids, process isolation, one solve, one matrix
    "mrtpp.store.*": "experiments",  # the results store, study records, best-knowns, published values
    "mrtpp.experiments.*": "experiments",  # the experiments of the studies that are not grids
    "mrtpp.report.*": "tools",  # tables and plots from stored results
    "mrtpp.perf.*": "tools",  # timing workloads side by side
    "mrtpp.studies.*": "tools",  # each study kind: its experiment (experiments/harness), its report (report)
    "mrtpp.cli.*": "cli",
    "mrtpp.__main__": "cli",  # the entry point of python -m mrtpp
}
"""Each folder's layer (``package.*``: the package and everything in it). The most specific row wins;
each row is one package of the cycle check."""

FORBIDDEN: dict[tuple[str, str], str] = {
    ("mrtpp.baselines.tasks.*", "mrtpp.baselines.paths.*"): "task solvers see cost matrices only, never a path planner",
    ("mrtpp.baselines.paths.*", "mrtpp.baselines.tasks.*"): "path planners know nothing of tasks",
    ("mrtpp.methods.auction", "mrtpp.methods.local_search"): "the proposed method does not depend on what is built on it",
    ("mrtpp.methods.*", "mrtpp.baselines.*"): "our methods do not depend on their baselines",
    ("mrtpp.report.*", "mrtpp.perf.*"): "the two tools are independent",
    ("mrtpp.perf.*", "mrtpp.report.*"): "the two tools are independent",
    ("mrtpp.report.*", "mrtpp.studies.*"): "reports read stored results; the studies call them, not the reverse",
}
"""``(importer, imported): reason``: imports between packages of one layer that are not allowed."""

METHOD_REUSE: dict[tuple[str, str], frozenset[str]] = {
    ("mrtpp.baselines.*", "mrtpp.methods.auction"): frozenset({"AuctionSolver", "run_auction", "BID_SIGNATURE"}),
    ("mrtpp.baselines.*", "mrtpp.methods.local_search"): frozenset({"AuctionLSSolver"}),
}
"""What a baseline may import from the proposed method: the method itself (LRCA runs the auction's loop,
``optimal`` starts from its routes). Generic helpers come from the contract, :mod:`mrtpp.core.solver`."""


def matches(pattern: str, module: str) -> bool:
    if pattern.endswith(".*"):
        package = pattern[:-2]
        return module == package or module.startswith(package + ".")
    return module == pattern


def row_of(module: str) -> str | None:
    """The most specific row of :data:`LAYERS` that covers ``module``."""
    rows = [pattern for pattern in LAYERS if matches(pattern, module)]
    return max(rows, key=lambda p: (len(p.rstrip(".*")), not p.endswith(".*")), default=None)


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_modules(root: Path = REPO) -> dict[str, Path]:
    """Every module of the ``mrtpp`` package, by name."""
    files = [p for p in sorted((root / "mrtpp").rglob("*.py")) if "__pycache__" not in p.parts]
    return {module_name(p, root): p for p in files}


def imports_of(module: str, tree: ast.AST, known: set[str], is_package: bool) -> list[tuple[str, int, list[str]]]:
    """``(imported module, line, names)`` for every import of a known module anywhere in ``tree``."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((alias.name, node.lineno, []))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the importing module's package
                package = module.split(".") if is_package else module.split(".")[:-1]
                package = package[:len(package) - (node.level - 1)]
                base = ".".join(package + ([base] if base else []))
            for alias in node.names:
                full = f"{base}.{alias.name}"
                found.append((full, node.lineno, []) if full in known else (base, node.lineno, [alias.name]))
    resolved: dict[tuple[str, int], list[str]] = {}
    for target, line, names in found:
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != module:
            resolved.setdefault((target, line), []).extend(names)
    return [(target, line, names) for (target, line), names in resolved.items()]


def violations(modules: dict[str, Path], root: Path = REPO) -> list[str]:
    """Every broken rule, as ``file:line: what``."""
    known = set(modules)
    problems = []
    edges: dict[tuple[str, str], list[str]] = {}
    for module, path in sorted(modules.items()):
        where = path.relative_to(root)
        row = row_of(module)
        if row is None:
            problems.append(f"{where}:1: module {module} has no layer (add it to LAYERS and docs/architecture.md)")
            continue
        layer = LAYERS[row]
        for target, line, names in imports_of(module, ast.parse(path.read_text(), str(path)), known,
                                              path.name == "__init__.py"):
            target_row = row_of(target)
            if target_row is None:
                continue  # reported as a module without a layer
            target_layer = LAYERS[target_row]
            at = f"{where}:{line}"
            if ORDER.index(target_layer) > ORDER.index(layer):
                problems.append(f"{at}: {module} ({layer}) imports {target} ({target_layer}), a higher layer")
            if target_layer != layer:
                continue
            for (importer, imported), reason in FORBIDDEN.items():
                if matches(importer, module) and matches(imported, target):
                    problems.append(f"{at}: {module} imports {target}: {reason}")
            for (importer, imported), allowed in METHOD_REUSE.items():
                if matches(importer, module) and matches(imported, target):
                    extra = sorted(set(names or ["(the whole module)"]) - allowed)
                    if extra:
                        problems.append(f"{at}: {module} imports {', '.join(extra)} from {target}: only the method "
                                        f"itself ({', '.join(sorted(allowed))}); generic helpers are in mrtpp.core.solver")
            if target_row != row:
                edges.setdefault((row, target_row), []).append(at)
    problems += package_cycles(edges)
    return problems


def package_cycles(edges: dict[tuple[str, str], list[str]]) -> list[str]:
    """A line per import that closes a cycle between packages of one layer (Tarjan's components)."""
    graph: dict[str, set[str]] = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    components: list[set[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                component.add(member)
                if member == node:
                    break
            components.append(component)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    problems = []
    for component in components:
        if len(component) > 1:
            cycle = " <-> ".join(sorted(component))
            problems += [f"{at}: {a} imports {b}, a cycle between packages of one layer ({cycle})"
                         for (a, b), places in sorted(edges.items()) if a in component and b in component
                         for at in places]
    return problems


def test_every_module_keeps_to_its_layer():
    modules = source_modules()
    assert "mrtpp.core.solver" in modules and "mrtpp.baselines.tasks.lrca" in modules
    problems = violations(modules)
    assert not problems, "\n".join(problems)


def test_every_table_row_names_a_module():
    modules = source_modules()
    unused = [pattern for pattern in LAYERS if not any(row_of(m) == pattern for m in modules)]
    assert not unused, f"LAYERS rows without a module: {unused}"


def write_tree(root: Path, files: dict[str, str]) -> dict[str, Path]:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return source_modules(root)


def test_the_check_sees_imports_inside_functions_relative_ones_and_cycles(tmp_path):
    modules = write_tree(tmp_path, {
        "mrtpp/__init__.py": "",
        "mrtpp/core/__init__.py": "",
        "mrtpp/core/errors.py": "",
        "mrtpp/core/solver.py": "def f():\n    from mrtpp.harness import config\n",
        "mrtpp/harness/__init__.py": "",
        "mrtpp/harness/config.py": "from ..report import build\n",
        "mrtpp/report/__init__.py": "",
        "mrtpp/report/build.py": "import mrtpp.core.errors\n",
        "mrtpp/methods/__init__.py": "",
        "mrtpp/methods/auction.py": "",
        "mrtpp/methods/hgs.py": "from mrtpp.baselines.tasks import lrca\n",
        "mrtpp/mystery.py": "",
        "mrtpp/sources/__init__.py": "",
        "mrtpp/sources/costs.py": "from mrtpp.planning import base\n",
        "mrtpp/planning/__init__.py": "",
        "mrtpp/planning/base.py": "from mrtpp.sources.costs import build\n",
        "mrtpp/baselines/__init__.py": "",
        "mrtpp/baselines/paths/__init__.py": "",
        "mrtpp/baselines/paths/grid.py": "",
        "mrtpp/baselines/tasks/__init__.py": "",
        "mrtpp/baselines/tasks/lrca.py": "from mrtpp.methods.auction import run_auction, check_compat\n"
                                          "from mrtpp.baselines.paths import grid\n",
    })
    problems = violations(modules, tmp_path)
    assert any(p.startswith("mrtpp/core/solver.py:2: mrtpp.core.solver (core) imports mrtpp.harness.config") for p in problems)
    assert any(p.startswith("mrtpp/harness/config.py:1: mrtpp.harness.config (experiments) imports mrtpp.report.build")
               for p in problems)
    assert any(p.startswith("mrtpp/methods/hgs.py:1: mrtpp.methods.hgs imports mrtpp.baselines.tasks.lrca: our methods")
               for p in problems)
    assert any(p.startswith("mrtpp/baselines/tasks/lrca.py:2: mrtpp.baselines.tasks.lrca imports "
                            "mrtpp.baselines.paths.grid: task solvers see cost matrices only") for p in problems)
    assert any(p.startswith("mrtpp/planning/base.py:1: mrtpp.planning.* imports mrtpp.sources.*, a cycle")
               for p in problems)
    assert any(p.startswith("mrtpp/baselines/tasks/lrca.py:1: mrtpp.baselines.tasks.lrca imports check_compat from "
                            "mrtpp.methods.auction") for p in problems)
    assert any(p.startswith("mrtpp/mystery.py:1: module mrtpp.mystery has no layer") for p in problems)
    assert not any("report/build.py" in p for p in problems)


def test_the_package_root_holds_no_module():
    """Every module lives in the folder of its layer; the root has only ``__init__`` and ``__main__``."""
    root = sorted(p.name for p in (REPO / "mrtpp").glob("*.py"))
    assert root == ["__init__.py", "__main__.py"]


@pytest.mark.parametrize("module, layer", [("mrtpp.methods.ovs", "solvers"), ("mrtpp.planning.base", "core"),
                                           ("mrtpp.cli.neural_astar", "cli"),
                                           ("mrtpp.baselines.paths.neural_astar.encoder", "solvers"),
                                           ("mrtpp", "core"), ("mrtpp.maps", "core"), ("mrtpp.harness", "experiments")])
def test_the_most_specific_row_wins(module, layer):
    assert LAYERS[row_of(module)] == layer


def test_the_tests_mirror_the_package_folders():
    """A test file sits in the folder of the package it tests (``tests/core/`` for ``mrtpp/core/``), or at
    the top of ``tests/`` when it checks the repository as a whole (docs, examples, layers, packaging)."""
    tests = REPO / "tests"
    misplaced = [str(p.relative_to(REPO)) for p in sorted(tests.rglob("test_*.py"))
                 if p.parent != tests and not (REPO / "mrtpp" / p.parent.relative_to(tests) / "__init__.py").is_file()]
    assert misplaced == []
