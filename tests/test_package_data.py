"""The data mrtpp reads at run time lives in the package and is declared as package data.

So a plain (non-editable) ``pip install`` carries it, and mrtpp finds it from any working folder.
"""

import tomllib
from pathlib import Path, PurePosixPath

import mrtpp
from mrtpp.harness import config
from mrtpp.experiments import paths
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.maps import MAPS_DIR, load_map
from mrtpp.report.vs_paper import PAPER_DIR, load_paper_fig3
from repo_paths import REPO


def declared(relative: str, globs: list[str]) -> bool:
    """Whether a package-relative file matches one of setuptools' globs (``*`` stays within a folder)."""
    path = PurePosixPath(relative)
    return any(len(path.parts) == len(PurePosixPath(g).parts) and path.match(g) for g in globs)


def test_every_file_under_mrtpp_scenarios_is_package_data():
    globs = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["mrtpp"]
    package = SCENARIO_DIR.parent
    files = sorted(p.relative_to(package).as_posix() for p in SCENARIO_DIR.rglob("*")
                   if p.is_file() and "__pycache__" not in p.parts)
    assert "scenarios/bench.toml" in files and "scenarios/maps/large.json" in files
    assert [f for f in files if not declared(f, globs)] == []


def test_data_is_found_inside_the_package_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    root = Path(mrtpp.__file__).resolve().parent
    for folder in (config.SCENARIO_DIR, paths.SCENARIO_DIR, MAPS_DIR, PAPER_DIR):
        assert folder.is_dir() and folder.is_relative_to(root), folder
    assert config.load_config("bench").name == "bench"
    assert load_map("small").name and len(load_paper_fig3()) == 15


def test_the_install_holds_one_top_level_package():
    """``pip install .`` adds ``mrtpp`` alone to site-packages: every package setuptools finds is inside it,
    and every folder of ``mrtpp/`` with modules is one of them."""
    from setuptools import find_packages

    found = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    packages = find_packages(REPO, include=found["include"], exclude=found.get("exclude", ()))
    assert {name.split(".")[0] for name in packages} == {"mrtpp"}
    folders = {".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "mrtpp").rglob("*.py")
               if "__pycache__" not in p.parts}
    assert folders <= set(packages), sorted(folders - set(packages))
