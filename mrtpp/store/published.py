"""Published reference values of a grid's problem files (the literature's best largest routes).

A group of problem files may name a CSV of published values (``published = { file, source }`` in its
scenario, :class:`mrtpp.harness.config.Group`): one row per file, ``file`` (the file's name) and
``best_published``. Each is keyed like a best-known solution, by the content of the problem as the
grid reads it (:func:`mrtpp.store.best_known.problem_digest`), so the registry and the reports find it
whatever the instance is called.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from mrtpp.harness.config import BenchConfig, Group
from mrtpp.store.best_known import Published, problem_digest
from mrtpp.core.errors import InputError


def _values(path: Path) -> dict[str, tuple[float, float]]:
    """Each file's published value and its rounding (half its last digit)."""
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    values = {}
    for number, row in enumerate(rows, start=2):
        try:
            text, name = row["best_published"].strip(), row["file"]
            value = float(text)
        except (KeyError, TypeError, ValueError, AttributeError):
            raise InputError(f"{path}: line {number}: expected columns file and best_published (a number)") from None
        if not math.isfinite(value) or value <= 0 or not name:
            raise InputError(f"{path}: line {number}: best_published must be a positive length")
        decimals = len(text.partition(".")[2]) if "e" not in text.lower() else 0
        values[name] = (value, 0.5 * 10.0 ** -decimals if decimals else 0.5)
    return values


def group_published(group: Group) -> dict[str, Published]:
    """The published values of ``group``'s problem files, by problem hash (none without a CSV)."""
    if not group.published:
        return {}
    values = _values(Path(group.published["file"]))
    out = {}
    for path in group.problems:
        name = Path(path).name
        if name in values:
            problem = group.read_problem(path)
            key = problem_digest(problem)
            value, rounding = values[name]
            out[key] = Published(key, problem.name, value, group.published["source"], rounding)
    return out


def grid_published(config: BenchConfig) -> dict[str, Published]:
    """Every group's published values (:func:`group_published`), by problem hash."""
    return {key: entry for group in config.groups for key, entry in group_published(group).items()}
