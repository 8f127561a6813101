"""The min-max mTSP literature instances shipped with mrtpp, and their best published largest tours.

``mrtpp/scenarios/literature/`` (package data, see its ``README.md``) holds twelve single-depot
instances in the mTSP text format (:mod:`mrtpp.sources.formats.mtsp`): ``mtsp51`` (TSPLIB's ``eil51``) with 3, 5
and 10 salesmen, and ``mtsp100`` and ``mtsp150`` (Carter and Ragsdale 2006) with 3 to 30. Each is named
``<instance>-m<salesmen>``, e.g. ``mtsp51-m3``, the name :func:`mrtpp.sources.formats.read_instance` gives its
problem. ``best-published.csv`` holds the least largest tour published for each, from the comparison
in Mahmoudinazlou and Kwon (Computers & Operations Research 162, 2024).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError
from mrtpp.sources.formats.read import read_instance
from mrtpp.core.problem import Problem

LITERATURE_DIR = SCENARIO_DIR / "literature"
"""The folder of the shipped instances (package data)."""
BEST_PUBLISHED = LITERATURE_DIR / "best-published.csv"
FIELDS = ("file", "instance", "salesmen", "best_published")


@dataclass(frozen=True)
class LiteratureInstance:
    """One shipped instance.

    Attributes
    ----------
    name : ``<instance>-m<salesmen>``, e.g. ``mtsp100-m20``.
    path : its mTSP text file.
    salesmen : the number of robots, all at the depot.
    best_published : the least largest tour published for it, in the file's length unit (real
        Euclidean distances).
    """

    name: str
    path: Path
    salesmen: int
    best_published: float


@lru_cache(maxsize=None)
def _instances() -> tuple[LiteratureInstance, ...]:
    """The rows of ``best-published.csv``, read once and checked."""
    try:
        with BEST_PUBLISHED.open(newline="") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as err:
        raise InputError(f"{BEST_PUBLISHED}: cannot read ({err.strerror or err})") from None
    instances = []
    for row_number, row in enumerate(rows, start=2):
        if any(not row.get(key) for key in FIELDS):
            raise InputError(f"{BEST_PUBLISHED}: row {row_number}: expected the columns {', '.join(FIELDS)}")
        try:
            salesmen, best = int(row["salesmen"]), float(row["best_published"])
        except ValueError:
            raise InputError(f"{BEST_PUBLISHED}: row {row_number}: salesmen and best_published must be "
                             f"numbers") from None
        if salesmen < 1 or not (math.isfinite(best) and best > 0):
            raise InputError(f"{BEST_PUBLISHED}: row {row_number}: expected a positive salesman count and "
                             f"best published value")
        instances.append(LiteratureInstance(f"{row['instance']}-m{salesmen}", LITERATURE_DIR / row["file"],
                                            salesmen, best))
    return tuple(instances)


def literature_instances() -> list[LiteratureInstance]:
    """Every shipped instance, in the order of ``best-published.csv`` (by size, then salesmen)."""
    return list(_instances())


def literature_instance(name: str) -> LiteratureInstance:
    """The shipped instance ``name`` (``mtsp51-m3``, ...).

    Raises
    ------
    InputError
        No shipped instance has that name.
    """
    for instance in _instances():
        if instance.name == name:
            return instance
    known = ", ".join(instance.name for instance in _instances())
    raise InputError(f"{name!r} is not a shipped literature instance (known: {known})")


def best_published(name: str) -> float:
    """The best published largest tour of the shipped instance ``name`` (:func:`literature_instance`)."""
    return literature_instance(name).best_published


def literature_problem(name: str) -> Problem:
    """The problem of the shipped instance ``name``: its salesmen as robots at the depot, real Euclidean
    distances, no task or distance limit (:func:`mrtpp.sources.formats.read_instance` with no options)."""
    return read_instance(literature_instance(name).path)
