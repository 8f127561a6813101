"""The min-max mTSP text format of the single-depot literature instances, as a :class:`NodeInstance`.

A file is a first line ``NAME EUC_2D m`` (the instance name, the distance type and the number ``m``
of salesmen), then one line ``id x y`` per city, ids 1 to ``n``, the depot first. As in the min-max
mTSP literature (Carter and Ragsdale 2006; Mahmoudinazlou and Kwon 2024), distances are the real,
unrounded Euclidean distances between the coordinates; ``real=False`` rounds them as TSPLIB's
``EUC_2D`` does instead. The ``m`` salesmen are the robots, all at the depot unless placed otherwise
(:func:`mrtpp.sources.formats.nodes.problem_from_nodes`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mrtpp.core.errors import InputError, shown
from mrtpp.core.problem import Problem
from mrtpp.sources.formats.edge_weights import euc_2d
from mrtpp.sources.formats.nodes import NodeInstance, problem_from_nodes
from mrtpp.sources.formats.read import READ_OPTIONS, FileFormat, first_line

DISTANCE_TYPE = "EUC_2D"
"""The only distance type the format's first line names."""


def is_mtsp(first_line: str) -> bool:
    """Whether a file's first non-blank line is ``NAME EUC_2D m`` (three words, the last an integer)."""
    words = first_line.split()
    return len(words) == 3 and ":" not in first_line and words[1] == DISTANCE_TYPE and words[2].isdigit()


def _city(words: list[str], source: str, line: int) -> tuple[int, float, float]:
    if len(words) != 3:
        raise InputError(f"{source}:{line}: expected 'id x y', got {len(words)} values")
    try:
        city, x, y = int(words[0]), float(words[1]), float(words[2])
    except ValueError:
        raise InputError(f"{source}:{line}: expected 'id x y' (an integer id, two numbers), got "
                         f"{shown(' '.join(words))}") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise InputError(f"{source}:{line}: city {city} has a coordinate that is not finite")
    return city, x, y


def parse_mtsp(text: str, source: str, *, real: bool = True) -> NodeInstance:
    """The cities, positions and distances of an mTSP file's text (module docstring).

    Parameters
    ----------
    text : the file's contents.
    source : the file's name, for error messages.
    real : unrounded Euclidean distances (the literature's); ``False`` rounds them as TSPLIB's ``EUC_2D``.

    Raises
    ------
    InputError
        One line naming the file and the line: a first line that is not ``NAME EUC_2D m``, a city line
        that is not ``id x y``, ids that are not 1 to ``n`` in order, fewer than two cities.
    """
    lines = [(number, raw.split()) for number, raw in enumerate(text.splitlines(), start=1) if raw.strip()]
    if not lines or not is_mtsp(" ".join(lines[0][1])):
        raise InputError(f"{source}:{lines[0][0] if lines else 1}: expected a first line 'NAME {DISTANCE_TYPE} m' "
                         f"(m salesmen)")
    name, _, salesmen = lines[0][1]
    if int(salesmen) < 1:
        raise InputError(f"{source}:{lines[0][0]}: the number of salesmen must be positive, got {salesmen}")
    cities = [_city(words, source, line) for line, words in lines[1:]]
    for (line, _), (city, _, _), expected in zip(lines[1:], cities, range(1, len(cities) + 1)):
        if city != expected:
            raise InputError(f"{source}:{line}: city id {city} where {expected} was expected (ids run 1 to n)")
    if len(cities) < 2:
        raise InputError(f"{source}: {len(cities)} cities; a depot and at least one other are needed")
    points = np.array([[x, y] for _, x, y in cities])
    return NodeInstance(name, points, euc_2d(points, real=real), int(salesmen), source)


def sniff(path: Path, text: str) -> bool:
    """Whether the file's first non-blank line is an mTSP first line (:func:`is_mtsp`)."""
    return is_mtsp(first_line(text))


def read(path: Path, text: str, *, real_distances: bool | None = None, **options) -> Problem:
    """The problem of an mTSP file: unrounded distances unless ``real_distances`` is ``False``, the robots
    placed by ``options`` (:func:`~mrtpp.sources.formats.nodes.problem_from_nodes`)."""
    return problem_from_nodes(parse_mtsp(text, str(path), real=real_distances is not False), **options)


MTSP_FILE = FileFormat("mtsp", "an mTSP file (first line 'NAME EUC_2D m')", (".txt",), frozenset(READ_OPTIONS),
                       sniff, read)
"""The registered format (:data:`mrtpp.core.registry.FILE_FORMATS`)."""
