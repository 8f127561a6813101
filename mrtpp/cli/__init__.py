"""The ``mrtpp`` command line (Typer). Bad input: one line on stderr and exit code 2, never a traceback.

Each command parses its options, calls the library and prints what comes back; the work is in ``harness/``, ``experiments/``,
``report/``, ``perf/``, ``studies/`` and the core modules (docs/architecture.md). One module per group of
commands: :mod:`~mrtpp.cli.maps`, :mod:`~mrtpp.cli.solve`, :mod:`~mrtpp.cli.studies`,
:mod:`~mrtpp.cli.best_known`, :mod:`~mrtpp.cli.perf` and :mod:`mrtpp.cli.neural_astar`; :mod:`~mrtpp.cli.ui` is
what they share, :mod:`~mrtpp.cli.plain` how their help shows (``-h``, plain metavars).
"""

from __future__ import annotations

import sys

import typer

from mrtpp.cli.app import app
from mrtpp.cli import solve, studies, perf, maps, best_known, neural_astar  # noqa: F401,I001 (each registers its commands, in --help order)
from mrtpp.core.errors import InputError


def _print_version(value: bool) -> None:
    """``--version`` / ``-V``: print ``mrtpp <version>`` (the installed package's, from pyproject.toml) and exit."""
    if value:
        import mrtpp

        print(f"mrtpp {mrtpp.__version__}")
        raise typer.Exit()


@app.callback()
def _app_options(
    version: bool = typer.Option(False, "--version", "-V", callback=_print_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    pass


def main() -> None:
    """Console-script entry point: run the app and turn bad input into one line and exit code 2."""
    try:
        app()
    except InputError as err:
        print(f"mrtpp: error: {err}", file=sys.stderr)
        sys.exit(2)
