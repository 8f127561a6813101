"""Every group and command answers -h and --help with plain help: flags with no metavar, values named
INT, FLOAT, NAME, NAMES, FILE, DIR, SPEC, STUDY (or a combination such as NAME|FILE), every default shown."""

import re

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from mrtpp.core.study import read_scenario
from mrtpp.cli import app

METAVARS = {"INT", "FLOAT", "NAME", "NAMES", "FILE", "DIR", "SPEC", "STUDY", "NAME|FILE", "SPEC|FILE", "ENV=FILE",
            "ADDRESS", "IDS"}


def commands(command, path=()):
    """``(path, click command)`` of the root and of every group and command under it."""
    yield path, command
    for name, sub in sorted(getattr(command, "commands", {}).items()):
        yield from commands(sub, (*path, name))


COMMANDS = dict(commands(get_command(app)))


def help_text(path, flag="--help") -> str:
    result = CliRunner().invoke(app, [*path, flag], env={"COLUMNS": "250"}, prog_name="mrtpp")
    assert result.exit_code == 0, result.output
    return result.output


@pytest.mark.parametrize("path", list(COMMANDS), ids=lambda path: " ".join(path) or "mrtpp")
def test_help_is_plain_and_answers_both_flags(path):
    text = help_text(path)
    assert help_text(path, "-h") == text
    assert f"Usage: mrtpp {' '.join(path)}".rstrip() in text
    assert not re.search(r"<[a-z]", text), text  # no <bool>, <int>, <path>, <list[str]>
    assert "{" not in text and "``" not in text, text
    assert "-h" in text and "--help" in text


@pytest.mark.parametrize("path", list(COMMANDS), ids=lambda path: " ".join(path) or "mrtpp")
def test_every_value_has_a_plain_metavar_and_every_default_is_shown(path):
    command = COMMANDS[path]
    context = command.make_context("mrtpp", [], resilient_parsing=True)
    values = []
    for param in command.get_params(context):
        shown = param.display_type_rich(context)
        if param.param_type_name == "argument":
            assert shown is None and param.metavar.removesuffix("...") in METAVARS, param.name
            continue
        if param.is_flag:
            assert shown is None, param.name
            continue
        assert shown in METAVARS, (param.name, shown)
        if param.param_type_name == "option" and not param.required:
            values.append(param)
            assert isinstance(param.show_default, str) or param.default is not None, param.name
    assert help_text(path).count("[default:") >= len(values)


def test_bench_help_shows_the_defaults_of_its_scenario():
    bench = read_scenario("bench")[1]
    text = help_text(["bench"])
    for value in (bench["trials"], bench["map"], bench["planner"], f"{bench['time_limit_s']:g}", bench["max_tasks"],
                  f"{bench['max_distance_m']:g}", f"{bench['robot_radius_m']:g}"):
        assert f"[default: {value}]" in text, value
    assert ", ".join(solver["name"] for solver in bench["solvers"]) in text


def test_one_meaning_per_option_name():
    """--workers is solves at a time, --matrix-workers the matrix builders, wherever each exists."""
    for path, command in COMMANDS.items():
        for param in command.params:
            if "--workers" in param.opts:
                assert "olves at a time" in param.help, path
            if "--matrix-workers" in param.opts:
                assert "matrices" in param.help and param.show_default == "all cores", path
            assert not {"--tests", "--seeds", "--crops"} & set(param.opts), path
    improve = {param.name: param for param in COMMANDS[("best-known", "improve")].params}
    assert improve["workers"].default == 1
    assert "--solver-seed" in {opt for param in COMMANDS[("plan",)].params for opt in param.opts}


@pytest.mark.parametrize("path", list(COMMANDS), ids=lambda path: " ".join(path) or "mrtpp")
def test_help_paragraphs_are_reflowed_not_broken_where_the_docstring_was(path):
    help_ = COMMANDS[path].help or ""
    for paragraph in help_.split("\n\n"):
        lines = paragraph.split("\n")
        assert len(lines) == 1 or any(line.lstrip().startswith(("- ", "* ")) for line in lines[1:]), paragraph
