"""The plug-in registries: the package's own entries, entry points and the environment, read at lookup
(never at import), and one malformed-entry error for every registry."""

import os
import subprocess
import sys

import pytest

from mrtpp.core import plugins, registry
from mrtpp.core.errors import InputError
from mrtpp.core.plugins import Registry, entry_point_entries, environment_entries
from cli_runner import assert_bad_input
from repo_paths import REPO

REGISTRIES = {"MRTPP_SOLVERS": registry.solvers, "MRTPP_PLANNERS": registry.planners,
              "MRTPP_STUDIES": registry.studies, "MRTPP_SOURCES": registry.sources, "MRTPP_FORMATS": registry.formats}


def write_entry_points(site, groups: dict[str, dict[str, str]]) -> None:
    """A minimal installed distribution in folder ``site`` whose entry points are ``groups``."""
    info = site / "mrtpp_test_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mrtpp-test-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("".join(
        f"[{group}]\n" + "".join(f"{name} = {target}\n" for name, target in entries.items())
        for group, entries in groups.items()))


def test_every_registry_is_its_own_entries_then_entry_points_then_the_environment(monkeypatch):
    own = {"a": "package.one:A", "b": "package.two:B"}
    monkeypatch.setattr(plugins, "_entry_points", lambda group: (("b", "plugin.mod:B"), ("c", "plugin.mod:C")))
    monkeypatch.setenv("MRTPP_TEST_THINGS", " c = mine.mod:C , d=mine.mod:D")
    things = Registry("thing", own, "MRTPP_TEST_THINGS", "mrtpp.things")
    assert things.table() == {"a": "package.one:A", "b": "plugin.mod:B", "c": "mine.mod:C", "d": "mine.mod:D"}
    assert things.names() == ["a", "b", "c", "d"] and "d" in things and "e" not in things
    own["e"] = "package.three:E"  # the package's own table is read at each lookup
    assert "e" in things


def test_a_name_resolves_to_its_object_and_a_bad_one_says_why(monkeypatch):
    monkeypatch.delenv("MRTPP_TEST_THINGS", raising=False)
    things = Registry("thing", {"errors": "mrtpp.core.errors:InputError", "gone": "mrtpp.core.errors:Nothing"},
                      "MRTPP_TEST_THINGS", "mrtpp.things")
    assert things.load("errors") is InputError
    with pytest.raises(InputError, match=r"unknown thing 'other' \(known: errors, gone\)"):
        things.load("other")
    with pytest.raises(InputError, match=r"thing 'gone': cannot load mrtpp.core.errors:Nothing"):
        things.load("gone")


@pytest.mark.parametrize("value", ["mine", "mine=", "=a.b:C", "mine=module", "mine=module:", "mine=a b:C",
                                   "mine=module:Class.attr"])
def test_a_malformed_environment_entry_is_one_input_error(monkeypatch, value):
    monkeypatch.setenv("MRTPP_TEST_THINGS", f"ok=a.b:C,{value}")
    with pytest.raises(InputError) as caught:
        environment_entries("MRTPP_TEST_THINGS")
    assert str(caught.value) == f"MRTPP_TEST_THINGS: entry '{value}' is not name=module:attr"


def test_entry_points_of_an_installed_distribution_are_read(tmp_path, monkeypatch):
    write_entry_points(tmp_path, {"mrtpp.test-things": {"mine": "my_module:Mine"}})
    monkeypatch.syspath_prepend(str(tmp_path))
    plugins._entry_points.cache_clear()
    try:
        assert entry_point_entries("mrtpp.test-things") == {"mine": "my_module:Mine"}
    finally:
        plugins._entry_points.cache_clear()


@pytest.mark.parametrize("variable", sorted(REGISTRIES))
def test_each_registry_refuses_a_malformed_entry_alike(monkeypatch, variable):
    monkeypatch.setenv(variable, "broken")
    with pytest.raises(InputError, match=f"^{variable}: entry 'broken' is not name=module:attr$"):
        REGISTRIES[variable].names()


PROBE = """
import os, sys
seen = []

def note(key):
    frame = sys._getframe(2)  # past note and the Watched method: who asked (not os or the mapping's mixins)
    while frame is not None and frame.f_globals.get("__name__") in ("os", "_collections_abc", "collections.abc"):
        frame = frame.f_back
    if frame is not None and frame.f_globals.get("__name__", "").startswith("mrtpp"):
        seen.append(key)

class Watched(type(os.environ)):
    def __getitem__(self, key):
        note(key)
        return super().__getitem__(key)

    def __contains__(self, key):
        note(key)
        return super().__contains__(key)

env = os.environ
os.environ = Watched(env._data, env.encodekey, env.decodekey, env.encodevalue, env.decodevalue)
import mrtpp.core.plugins, mrtpp.core.registry, mrtpp.core.study, mrtpp.harness.config, mrtpp.sources.formats
import mrtpp.cli
print(sorted({key for key in seen if key.startswith("MRTPP_")}))
from mrtpp.core import registry
from mrtpp.core.errors import InputError
try:
    registry.task_solver("auction")
except InputError as err:
    print(err)
print(sorted({key for key in seen if key.startswith("MRTPP_")}))
"""


def test_importing_reads_no_environment_variable_the_first_lookup_does():
    env = {**os.environ, "MRTPP_SOLVERS": "broken", "MRTPP_PLANNERS": "broken", "MRTPP_STUDIES": "broken",
           "MRTPP_SOURCES": "broken", "MRTPP_FORMATS": "broken"}
    run = subprocess.run([sys.executable, "-c", PROBE], cwd=REPO, env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == ["[]", "MRTPP_SOLVERS: entry 'broken' is not name=module:attr",
                                       "['MRTPP_SOLVERS']"]  # malformed entries everywhere: only the lookup reads one


def mrtpp_with(cwd, *args, **variables):
    env = {**os.environ, **variables}
    return subprocess.run([sys.executable, "-m", "mrtpp", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


EXAMPLES = REPO / "examples"


@pytest.mark.parametrize("variable, args", [
    ("MRTPP_SOLVERS", ("plan", "--problem", EXAMPLES / "problem.json", "--solver", "auction")),
    ("MRTPP_PLANNERS", ("paths", "--map", EXAMPLES / "map.json", "--cases", EXAMPLES / "path-cases.json",
                        "--planners", "exact", "--out", "paths.csv")),
    ("MRTPP_STUDIES", ("reproduce", EXAMPLES / "grid.toml", "--results", "results")),
    ("MRTPP_SOURCES", ("reproduce", EXAMPLES / "grid.toml", "--results", "results")),
    ("MRTPP_FORMATS", ("convert", REPO / "tests/data/formats/euc5.tsp", "--robots", 2, "--out", "p.json")),
])
def test_the_command_line_shows_a_malformed_entry_as_one_line_and_exit_2(tmp_path, variable, args):
    result = mrtpp_with(tmp_path, *args, **{variable: "mine=no-colon"})
    assert_bad_input(result, f"{variable}: entry 'mine=no-colon' is not name=module:attr")
    assert not (tmp_path / "results").exists()


def test_a_malformed_entry_point_is_the_same_one_line(tmp_path):
    write_entry_points(tmp_path / "site", {"mrtpp.solvers": {"mine": "no-colon"}})
    result = mrtpp_with(tmp_path, "plan", "--problem", EXAMPLES / "problem.json", "--solver", "auction",
                        PYTHONPATH=tmp_path / "site")
    assert_bad_input(result, "entry point group mrtpp.solvers: entry 'mine = no-colon' is not name=module:attr")
