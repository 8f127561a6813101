"""The TSPLIB reader: a ``TSP`` or ``ATSP`` file (Reinelt, "TSPLIB 95", 1995) as a :class:`NodeInstance`.

Read here: the specification keywords (``NAME``, ``TYPE``, ``DIMENSION``, ``EDGE_WEIGHT_TYPE``,
``EDGE_WEIGHT_FORMAT``, ...), ``NODE_COORD_SECTION``, ``EDGE_WEIGHT_SECTION`` and
``DISPLAY_DATA_SECTION``; the other sections of the format (depots, demands, fixed edges, tours) are
skipped. Distances follow the file's ``EDGE_WEIGHT_TYPE``: ``EUC_2D``, ``CEIL_2D``, ``ATT``, ``GEO``
or ``EXPLICIT`` in any of TSPLIB's nine matrix layouts (:mod:`mrtpp.sources.formats.edge_weights`). With
``real=True`` an ``EUC_2D`` or ``CEIL_2D`` file gives unrounded Euclidean distances, as the min-max
mTSP literature uses them.

Node positions are the coordinates. An explicit file gives none; its positions are then its
``DISPLAY_DATA_SECTION`` (or a ``NODE_COORD_SECTION``) when it has one, and otherwise a classical
multidimensional scaling of the symmetrised matrix ``(D + D^T) / 2`` into the plane (Torgerson 1952):
points whose straight-line distances come closest to the matrix, exact when the matrix is Euclidean
in the plane. The auction compares straight-line lengths between positions when it reviews crossing
routes, so stand-in positions keep the geometry of the matrix rather than piling every node on one
point. GEO positions are the file's ``DDD.MM`` latitude and longitude as they stand.

Why a reader of our own: the two TSPLIB readers on PyPI each miss part of what mrtpp needs.

- ``vrplib`` 2.2.0 (maintained, needs only NumPy) computes ``EUC_2D`` without TSPLIB's rounding and
  ``CEIL_2D`` with it, but has neither ``ATT`` nor ``GEO``; of the explicit layouts it reads only
  ``FULL_MATRIX`` (one matrix row per line: a row wrapped over several lines fails) and
  ``LOWER_ROW``.
- ``tsplib95`` 0.7.1 has every distance function and all nine layouts, but only TSPLIB's integer
  distances (unrounded Euclidean ones mean calling its distance function pair by pair), computes
  each pair with a Python call, uses ``math.pi`` where TSPLIB's GEO conversion uses 3.141592, and
  gives 1 rather than 0 from a GEO node to itself. It has had no release since May 2020 and needs
  Click, Deprecated, ``networkx~=2.1`` and ``tabulate~=0.8.7``: installing it would downgrade the
  networkx 3 that the environment already holds.

The definitions fit in one small NumPy module, so the reader depends on nothing new.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.sparse.linalg import eigsh

from mrtpp.core.errors import InputError, shown
from mrtpp.core.problem import Problem
from mrtpp.sources.formats.edge_weights import COORDINATE_TYPES, EXPLICIT_FORMATS, REAL_TYPES, explicit_count, explicit_matrix
from mrtpp.sources.formats.nodes import NodeInstance, problem_from_nodes
from mrtpp.sources.formats.read import READ_OPTIONS, FileFormat, first_line

SPECIFICATION_KEYWORDS = ("NAME", "TYPE", "COMMENT", "DIMENSION", "CAPACITY", "EDGE_WEIGHT_TYPE",
                          "EDGE_WEIGHT_FORMAT", "EDGE_DATA_FORMAT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE")
DATA_SECTIONS = ("NODE_COORD_SECTION", "DEPOT_SECTION", "DEMAND_SECTION", "EDGE_DATA_SECTION",
                 "FIXED_EDGES_SECTION", "DISPLAY_DATA_SECTION", "TOUR_SECTION", "EDGE_WEIGHT_SECTION")
PROBLEM_TYPES = ("TSP", "ATSP")
EDGE_WEIGHT_TYPES = (*COORDINATE_TYPES, "EXPLICIT")


def keyword(line: str) -> str:
    """The word a TSPLIB line starts with, up to a colon or a blank (upper case)."""
    head = line.partition(":")[0].split()
    return head[0].upper() if head else ""


def is_tsplib(first_line: str) -> bool:
    """Whether a file's first non-blank line is a TSPLIB keyword line."""
    return keyword(first_line) in SPECIFICATION_KEYWORDS + DATA_SECTIONS


@dataclass
class _Section:
    line: int
    rows: list[tuple[int, list[str]]] = field(default_factory=list)


@dataclass
class _Parsed:
    source: str
    specification: dict[str, tuple[str, int]] = field(default_factory=dict)
    sections: dict[str, _Section] = field(default_factory=dict)

    def value(self, key: str) -> str | None:
        return self.specification[key][0] if key in self.specification else None

    def at(self, key: str) -> str:
        """``file:line`` of a keyword or section."""
        line = self.specification[key][1] if key in self.specification else self.sections[key].line
        return f"{self.source}:{line}"


def _parse(text: str, source: str) -> _Parsed:
    """Keywords and sections, each with its line; data rows are split but not read as numbers yet."""
    parsed = _Parsed(source)
    current = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        word = keyword(line)
        if word == "EOF":
            break
        if word in SPECIFICATION_KEYWORDS or word in DATA_SECTIONS:
            if word in parsed.specification or word in parsed.sections:
                raise InputError(f"{source}:{number}: {word} appears a second time")
        if word in SPECIFICATION_KEYWORDS:
            value = line.partition(":")[2] if ":" in line else line[len(line.split()[0]):]
            parsed.specification[word] = (value.strip(), number)
            current = None
        elif word in DATA_SECTIONS:
            current = parsed.sections[word] = _Section(number)
        elif current is not None:
            current.rows.append((number, line.split()))
        else:
            raise InputError(f"{source}:{number}: {shown(line.partition(':')[0].split()[0])} is not a TSPLIB keyword")
    return parsed


def _number(token: str, source: str, line: int) -> float:
    try:
        value = float(token)
    except ValueError:
        raise InputError(f"{source}:{line}: {shown(token)} is not a number") from None
    if not np.isfinite(value):
        raise InputError(f"{source}:{line}: {shown(token)} is not a finite number")
    return value


def _numbers(rows: list[tuple[int, list[str]]], source: str) -> np.ndarray:
    """Every token of ``rows`` as one float64 array (converted at once; token by token only where a
    token is bad, to name its line)."""
    try:
        values = np.array([token for _, tokens in rows for token in tokens], dtype=np.float64)
    except ValueError:
        values = None
    if values is None or not np.isfinite(values).all():
        values = np.array([_number(token, source, line) for line, tokens in rows for token in tokens])
    return values


def _points(parsed: _Parsed, name: str, n_nodes: int) -> np.ndarray:
    """The ``(n, 2)`` coordinates of a ``NODE_COORD_SECTION`` or ``DISPLAY_DATA_SECTION``, in node order."""
    source, section = parsed.source, parsed.sections[name]
    if len(section.rows) != n_nodes:
        raise InputError(f"{parsed.at(name)}: {name} lists {len(section.rows)} nodes, but DIMENSION is {n_nodes}")
    points = np.full((n_nodes, 2), np.nan)
    for line, tokens in section.rows:
        if len(tokens) != 3:
            raise InputError(f"{source}:{line}: {name}: expected 'id x y' (two coordinates), got "
                             f"{len(tokens)} values")
        node = _number(tokens[0], source, line)
        if node != int(node) or not 1 <= node <= n_nodes:
            raise InputError(f"{source}:{line}: {name}: node id {tokens[0]} is not one of 1 to {n_nodes}")
        if not np.isnan(points[int(node) - 1, 0]):
            raise InputError(f"{source}:{line}: {name}: node {int(node)} is listed a second time")
        points[int(node) - 1] = [_number(tokens[1], source, line), _number(tokens[2], source, line)]
    return points


def _dimension(parsed: _Parsed) -> int:
    text = parsed.value("DIMENSION")
    if text is None:
        raise InputError(f"{parsed.source}: missing DIMENSION")
    if not text.isdigit() or int(text) < 1:
        raise InputError(f"{parsed.at('DIMENSION')}: DIMENSION: expected a positive integer, got {shown(text)}")
    return int(text)


def _edge_weight_type(parsed: _Parsed, real: bool) -> str:
    problem_type = parsed.value("TYPE")
    if problem_type is not None and (problem_type.split() or [""])[0] not in PROBLEM_TYPES:
        raise InputError(f"{parsed.at('TYPE')}: TYPE: {shown(problem_type)} is not read here "
                         f"(only {' and '.join(PROBLEM_TYPES)})")
    weight_type = parsed.value("EDGE_WEIGHT_TYPE")
    if weight_type is None:
        raise InputError(f"{parsed.source}: missing EDGE_WEIGHT_TYPE")
    if weight_type not in EDGE_WEIGHT_TYPES:
        raise InputError(f"{parsed.at('EDGE_WEIGHT_TYPE')}: EDGE_WEIGHT_TYPE: unknown or unsupported type "
                         f"{shown(weight_type)} (supported: {', '.join(EDGE_WEIGHT_TYPES)})")
    if real and weight_type not in REAL_TYPES:
        raise InputError(f"{parsed.at('EDGE_WEIGHT_TYPE')}: real distances are defined for EDGE_WEIGHT_TYPE "
                         f"{' or '.join(REAL_TYPES)}, not {weight_type}")
    coordinate_type = parsed.value("NODE_COORD_TYPE")
    if coordinate_type not in (None, "TWOD_COORDS", "NO_COORDS"):
        raise InputError(f"{parsed.at('NODE_COORD_TYPE')}: NODE_COORD_TYPE: {shown(coordinate_type)} is not "
                         f"read here (only TWOD_COORDS)")
    return weight_type


def _require(parsed: _Parsed, section: str, why: str) -> None:
    if section not in parsed.sections:
        raise InputError(f"{parsed.source}: missing {section}, which {why} needs")


def _explicit(parsed: _Parsed, n_nodes: int) -> np.ndarray:
    layout = parsed.value("EDGE_WEIGHT_FORMAT")
    if layout is None:
        raise InputError(f"{parsed.source}: missing EDGE_WEIGHT_FORMAT, which EDGE_WEIGHT_TYPE EXPLICIT needs")
    if layout not in EXPLICIT_FORMATS:
        raise InputError(f"{parsed.at('EDGE_WEIGHT_FORMAT')}: EDGE_WEIGHT_FORMAT: unknown layout {shown(layout)} "
                         f"(known: {', '.join(EXPLICIT_FORMATS)})")
    _require(parsed, "EDGE_WEIGHT_SECTION", "EDGE_WEIGHT_TYPE EXPLICIT")
    values = _numbers(parsed.sections["EDGE_WEIGHT_SECTION"].rows, parsed.source)
    expected = explicit_count(layout, n_nodes)
    if len(values) != expected:
        raise InputError(f"{parsed.at('EDGE_WEIGHT_SECTION')}: EDGE_WEIGHT_SECTION: layout {layout} of DIMENSION "
                         f"{n_nodes} holds {expected} numbers, got {len(values)}")
    matrix = explicit_matrix(values, layout, n_nodes)
    negative = np.argwhere(matrix < 0.0)
    if len(negative):
        a, b = negative[0]
        raise InputError(f"{parsed.at('EDGE_WEIGHT_SECTION')}: EDGE_WEIGHT_SECTION: the distance from node {a + 1} "
                         f"to node {b + 1} is negative ({matrix[a, b]:g})")
    return matrix


def stand_in_points(distances: np.ndarray) -> np.ndarray:
    """``(n, 2)`` positions for a matrix without coordinates: classical MDS of ``(D + D^T) / 2``.

    The doubly centred ``-D^2 / 2`` is the Gram matrix of points with those distances when there are
    such points; its two leading eigenvectors, scaled by the square roots of their eigenvalues (0 for
    a negative one), are the best such points in the plane. The two eigenpairs come from a Lanczos
    solver (ARPACK, ``O(n^2)`` per iteration) started from a fixed vector, each vector's sign chosen so
    that its largest entry is positive: the same matrix always gives the same points.
    """
    n_nodes = len(distances)
    squared = ((distances + distances.T) / 2.0) ** 2
    gram = -0.5 * (squared - squared.mean(axis=0) - squared.mean(axis=1)[:, None] + squared.mean())
    if n_nodes <= 3:
        values, vectors = np.linalg.eigh(gram)
    else:
        values, vectors = eigsh(gram, k=2, which="LA", v0=np.linspace(1.0, 2.0, n_nodes))
    order = np.argsort(values)[::-1][:2]
    values, vectors = values[order], vectors[:, order]
    largest = vectors[np.abs(vectors).argmax(axis=0), np.arange(vectors.shape[1])]
    vectors = vectors * np.where(largest < 0, -1.0, 1.0)
    points = np.zeros((n_nodes, 2))
    points[:, :len(values)] = vectors * np.sqrt(np.maximum(values, 0.0))
    return points


def parse_tsplib(text: str, source: str, *, real: bool = False) -> NodeInstance:
    """The nodes, positions and distances of a TSPLIB file's text (module docstring).

    Parameters
    ----------
    text : the file's contents.
    source : the file's name, for the instance name when it has no ``NAME`` and for error messages.
    real : unrounded Euclidean distances for ``EUC_2D`` and ``CEIL_2D`` instead of TSPLIB's integers.

    Raises
    ------
    InputError
        One line naming the file and, where there is one, the line: an unknown keyword or type, a missing
        keyword or section, a section that does not match ``DIMENSION``, a value that is not a number.
    """
    parsed = _parse(text, source)
    n_nodes = _dimension(parsed)
    weight_type = _edge_weight_type(parsed, real)
    if weight_type == "EXPLICIT":
        distances = _explicit(parsed, n_nodes)
        shown_at = [name for name in ("DISPLAY_DATA_SECTION", "NODE_COORD_SECTION") if name in parsed.sections]
        points = _points(parsed, shown_at[0], n_nodes) if shown_at else stand_in_points(distances)
    else:
        _require(parsed, "NODE_COORD_SECTION", f"EDGE_WEIGHT_TYPE {weight_type}")
        points = _points(parsed, "NODE_COORD_SECTION", n_nodes)
        measure = COORDINATE_TYPES[weight_type]
        distances = measure(points, real=real) if weight_type in REAL_TYPES else measure(points)
    name = parsed.value("NAME") or Path(source).name.split(".")[0]
    return NodeInstance(name, points, distances, None, source)


def sniff(path: Path, text: str) -> bool:
    """Whether the file's first non-blank line is a TSPLIB keyword line (:func:`is_tsplib`)."""
    return is_tsplib(first_line(text))


def read(path: Path, text: str, *, real_distances: bool | None = None, **options) -> Problem:
    """The problem of a TSPLIB file: TSPLIB's distances (unrounded Euclidean ones with ``real_distances``),
    the robots placed by ``options`` (:func:`~mrtpp.sources.formats.nodes.problem_from_nodes`)."""
    return problem_from_nodes(parse_tsplib(text, str(path), real=bool(real_distances)), **options)


TSPLIB_FILE = FileFormat("tsplib", "a TSPLIB file", (".tsp", ".atsp", ".tsp.gz", ".atsp.gz"), frozenset(READ_OPTIONS),
                         sniff, read)
"""The registered format (:data:`mrtpp.core.registry.FILE_FORMATS`)."""
