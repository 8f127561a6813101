"""What every command shares: the two consoles (notes on stderr, results on stdout), progress bars, tables,
the :class:`mrtpp.core.study.StudyUi` of the command line, and the help text and default of ``--best-known``."""

from __future__ import annotations

import sys

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

console = Console(stderr=True, soft_wrap=True)
BK_HELP = ("The best-known registry every results folder shares: read for the gaps, offered this store's "
           "best-knowns.")
BK_DEFAULT = "$MRTPP_BEST_KNOWN, else results/best-known.json under the current folder"
out = Console(soft_wrap=True, width=None if sys.stdout.isatty() else 160)


def progress_bars() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), console=console, transient=False)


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

    note = staticmethod(console.print)
    say = staticmethod(out.print)
    table = staticmethod(print_table)
    progress = staticmethod(progress_bars)


def exit_with(code: int) -> None:
    if code:
        raise typer.Exit(code)
