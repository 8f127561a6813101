"""What every command shares: the two consoles (notes on stderr, results on stdout), progress bars, tables,
the :class:`mrtpp.core.study.StudyUi` of the command line, and the help text and default of ``--best-known``."""

from __future__ import annotations

import sys
from functools import cached_property
from typing import Callable

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn


class LazyConsole:
    """A :class:`rich.console.Console` made by ``make()`` on its first use, which it then stands for: making
    one reads the terminal's settings (``COLUMNS``, ``NO_COLOR``, ...), which importing a command must not."""

    def __init__(self, make: Callable[[], Console]) -> None:
        self._make = make

    @cached_property
    def target(self) -> Console:
        """The console itself, made on first use."""
        return self._make()

    def __getattr__(self, name: str):
        return getattr(self.target, name)


console = LazyConsole(lambda: Console(stderr=True, soft_wrap=True))
BK_HELP = ("The best-known registry every results folder shares: read for the gaps, offered this store's "
           "best-knowns.")
BK_DEFAULT = "$MRTPP_BEST_KNOWN, else results/best-known.json under the current folder"
out = LazyConsole(lambda: Console(soft_wrap=True, width=None if sys.stdout.isatty() else 160))


def progress_bars() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), console=console.target, transient=False)


def csv_list(text: str) -> list[str]:
    return [item.strip() for item in text.split(",") if item.strip()]


def print_table(title: str, columns, rows, no_wrap: bool = False) -> None:
    """Print rows of text cells as a rich table, every column right-aligned."""
    from rich.table import Table

    view = Table(title=title)
    for column in columns:
        view.add_column(column, justify="right", no_wrap=no_wrap)
    for cells in rows:
        view.add_row(*cells)
    out.print(view)


class CliUi:
    """The :class:`mrtpp.core.study.StudyUi` of the command line: notes on stderr, lines and tables on stdout."""

    table = staticmethod(print_table)
    progress = staticmethod(progress_bars)

    @staticmethod
    def note(*objects, **options) -> None:
        console.print(*objects, **options)

    @staticmethod
    def say(*objects, **options) -> None:
        out.print(*objects, **options)


def exit_with(code: int) -> None:
    if code:
        raise typer.Exit(code)
