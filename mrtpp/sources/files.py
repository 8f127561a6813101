"""The ``problems`` source: instance files, each one fixed problem with its own points, matrices and limits.

A group's ``problems = [...]`` names files and folders, relative to the scenario file; a folder stands for
its files of every registered format (:func:`mrtpp.sources.formats.problem_suffixes`), in natural order
(``mtsp51_10`` after ``mtsp51_5``). Each file is run as trial 0 under its file name without its suffixes
(its stem). ``read`` holds the reading options (:data:`GROUP_READ_OPTIONS`) for the files of the formats
that take them (TSPLIB, the min-max mTSP text format; an ``mrtpp-problem/1`` file holds its own).
``published = { file, source }`` names a CSV of published values (columns ``file`` and
``best_published``): the best published largest route of each file, offered to the best-known registry.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from mrtpp.core.errors import InputError
from mrtpp.sources.base import BuildMatrices, Grid, PublishedValue, SourcedProblem
from mrtpp.sources.formats import problem_suffixes, read_problem
from mrtpp.sources.scenario import is_spec

KEY = "problems"
"""The group key of this source (its name in :data:`mrtpp.core.registry.INSTANCE_SOURCES`)."""
GROUP_READ_OPTIONS = ("robots", "depots", "real_distances", "max_tasks", "max_distance")
"""The reading options a group's ``read`` may give (:func:`mrtpp.sources.formats.read_instance`)."""


def problem_name(path: str) -> str:
    """The instance name of a problem file in a grid: its file name without its suffixes."""
    name = Path(path).name
    suffix = next((s for s in sorted(problem_suffixes(), key=len, reverse=True) if name.endswith(s)), "")
    return name[:len(name) - len(suffix)] if suffix else Path(path).stem


def _natural(path: Path) -> list:
    """Sort key: the file name with its runs of digits as numbers (``mtsp51_10`` after ``mtsp51_5``)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def problem_files(base: Path, items, where: str) -> tuple[str, ...]:
    """The problem files ``items`` name (files, or folders of instance files), relative to ``base``, in order."""
    if not isinstance(items, list) or not all(isinstance(item, str) for item in items):
        raise InputError(f"{where}: '{KEY}' must be a list of problem files or folders")
    suffixes = problem_suffixes()
    found = []
    for item in items:
        path = Path(item) if Path(item).is_absolute() else base / item
        if path.is_dir():
            listed = sorted((p for p in path.iterdir() if p.is_file() and p.name.endswith(suffixes)), key=_natural)
            if not listed:
                raise InputError(f"{where}: problem folder '{item}' holds no instance file ({', '.join(suffixes)})")
            found += listed
        elif path.is_file():
            found.append(path)
        else:
            raise InputError(f"{where}: no problem file or folder '{item}'")
    return tuple(str(path) for path in found)


def published_values(path: Path) -> dict[str, tuple[float, float]]:
    """Each file's published value and its rounding (half its last digit) in the CSV ``path``.

    Raises
    ------
    InputError
        A line without a file name and a positive number (naming the line).
    """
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


@dataclass(frozen=True)
class ProblemFiles:
    """The problem files ``paths``, read with the options ``read``; ``published`` names their published
    values, ``{"file": CSV path, "source": who published}`` (module docstring)."""

    paths: tuple[str, ...]
    read: dict = field(default_factory=dict)
    publication: dict = field(default_factory=dict)
    options: ClassVar[frozenset[str]] = frozenset({"read", "published"})

    @classmethod
    def from_table(cls, table: dict, base: Path, where: str) -> "ProblemFiles":
        paths = problem_files(base, table[KEY], where)
        read = table.get("read", {})
        if not isinstance(read, dict) or set(read) - set(GROUP_READ_OPTIONS):
            raise InputError(f"{where}: 'read' takes {', '.join(GROUP_READ_OPTIONS)}")
        publication = table.get("published", {})
        if publication:
            if not (isinstance(publication, dict) and set(publication) == {"file", "source"}):
                raise InputError(f"{where}: 'published' takes file (a CSV of file, best_published) and source")
            csv_path = Path(publication["file"])
            csv_path = csv_path if csv_path.is_absolute() else base / csv_path
            if not csv_path.is_file():
                raise InputError(f"{where}: no published-values file '{publication['file']}'")
            publication = {"file": str(csv_path), "source": str(publication["source"])}
        return cls(paths, dict(read), dict(publication))

    @classmethod
    def from_dict(cls, data: dict) -> "ProblemFiles":
        return cls(tuple(data[KEY]), dict(data.get("read", {})), dict(data.get("published", {})))

    def to_dict(self) -> dict:
        """``problems``, and ``read`` and ``published`` when given."""
        return {KEY: list(self.paths), **({"read": self.read} if self.read else {}),
                **({"published": self.publication} if self.publication else {})}

    def cells(self, trials: int) -> list[tuple[str, int]]:
        """Every file once, as trial 0, whatever the grid's trials: a file is one fixed problem."""
        return [(problem_name(path), 0) for path in self.paths]

    def origin(self, instance: str) -> str:
        return f"problem file {self._path(instance)}"

    def _path(self, instance: str) -> str:
        return next(path for path in self.paths if problem_name(path) == instance)

    def validate(self, grid: Grid) -> None:
        """Every file read; a file named like a random draw (``T30R5.json``) is refused."""
        for path in self.paths:
            if is_spec(problem_name(path)):
                raise InputError(f"problem file {path}: a name such as '{problem_name(path)}' is a random draw's; "
                                 "rename the file")
            read_problem(path, self.read)

    def problem(self, instance: str, trial: int, grid: Grid, build: BuildMatrices) -> SourcedProblem:
        """The file's problem as it stands (no matrices built), listed as ``file:<name>``."""
        return SourcedProblem(read_problem(self._path(instance), self.read), 0, 0.0, f"file:{instance}")

    def published(self) -> list[PublishedValue]:
        """The published value of each file the CSV lists (none without one)."""
        if not self.publication:
            return []
        values = published_values(Path(self.publication["file"]))
        found = []
        for path in self.paths:
            if Path(path).name in values:
                value, rounding = values[Path(path).name]
                found.append(PublishedValue(read_problem(path, self.read), value, rounding,
                                            self.publication["source"]))
        return found
