"""One entry point for every instance file mrtpp reads, and the converter to ``mrtpp-problem/1``.

:func:`read_instance` tells the format from the file's start: a JSON object is an ``mrtpp-problem/1``
file (:func:`mrtpp.core.problem.load_problem`); a first line ``NAME EUC_2D m`` is the min-max mTSP text
format (:mod:`mrtpp.sources.formats.mtsp`); a first line with a TSPLIB keyword (``NAME :``, ``TYPE :``, ...)
is a TSPLIB file (:mod:`mrtpp.sources.formats.tsplib`). A TSPLIB or mTSP file whose name ends in ``.gz`` is
read through gzip, as TSPLIB distributes its files. :func:`convert` writes any of them as an ``mrtpp-problem/1`` file.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Sequence

from mrtpp.core.errors import InputError
from mrtpp.sources.formats.mtsp import is_mtsp, parse_mtsp
from mrtpp.sources.formats.nodes import problem_from_nodes
from mrtpp.sources.formats.tsplib import is_tsplib, parse_tsplib
from mrtpp.core.problem import PROBLEM_FORMAT, Problem, load_problem, problem_to_dict

FORMATS = (PROBLEM_FORMAT, "tsplib", "mtsp")
"""The formats :func:`read_instance` tells apart (:func:`instance_format`)."""


def _text(path: Path) -> str:
    try:
        if path.name.endswith(".gz"):
            with gzip.open(path, "rt") as stream:
                return stream.read()
        return path.read_text()
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    except (UnicodeDecodeError, EOFError):
        raise InputError(f"{path}: not a text file") from None


def _format_of(text: str, source: str) -> str:
    first = next((line for line in text.splitlines() if line.strip()), "")
    if first.lstrip().startswith("{"):
        return PROBLEM_FORMAT
    if is_mtsp(first):
        return "mtsp"
    if is_tsplib(first):
        return "tsplib"
    raise InputError(f"{source}: unknown format: expected a TSPLIB file, an mTSP file (first line "
                     f"'NAME EUC_2D m') or an {PROBLEM_FORMAT} JSON file")


def instance_format(path: str | Path) -> str:
    """Which of :data:`FORMATS` the file ``path`` is in (module docstring).

    Raises
    ------
    InputError
        The file cannot be read, or it is in none of the formats.
    """
    return _format_of(_text(Path(path)), str(path))


def read_instance(path: str | Path, *, robots: int | None = None, depots: int | Sequence[int] | None = None,
                  real_distances: bool | None = None, max_tasks: int | Sequence[int] | None = None,
                  max_distance: float | Sequence[float] | None = None, discount: float | None = None,
                  distance_unit: float | None = None) -> Problem:
    """The :class:`~mrtpp.core.problem.Problem` in a TSPLIB, mTSP or ``mrtpp-problem/1`` file.

    The options place robots on a TSPLIB or mTSP file's nodes (see
    :func:`mrtpp.sources.formats.nodes.problem_from_nodes`); an ``mrtpp-problem/1`` file holds all of that
    itself and takes none of them. The problem is named ``<NAME>-m<robots>``.

    Parameters
    ----------
    path : the file.
    robots : the number of robots; an mTSP file's own ``m`` by default, one per depot when ``depots`` is a
        sequence. A TSPLIB file names none, so give one of the two.
    depots : 1-based node ids: ``None`` puts every robot at node 1, one id every robot at that node, a
        sequence one robot at each (several may share a node). Depot nodes are not tasks.
    real_distances : ``None`` follows the format: TSPLIB's rounding for a TSPLIB file, unrounded
        Euclidean distances for an mTSP file. ``True`` gives unrounded ones for a TSPLIB ``EUC_2D`` or
        ``CEIL_2D`` file, ``False`` rounds an mTSP file's as ``EUC_2D``.
    max_tasks, max_distance : each robot's limits; none by default (the number of tasks, ``inf``).
    discount, distance_unit : ``lambda`` of equation (1) and its length unit; the defaults of
        :meth:`Problem.from_matrices <mrtpp.core.problem.Problem.from_matrices>` (0.95, 1000).

    Raises
    ------
    InputError
        One line naming the file (and the line, where one is at fault): an unreadable file or an
        unknown format, a malformed file (see :func:`~mrtpp.sources.formats.tsplib.parse_tsplib`,
        :func:`~mrtpp.sources.formats.mtsp.parse_mtsp`, :func:`~mrtpp.core.problem.load_problem`), options that do
        not fit the file.
    """
    path = Path(path)
    text = _text(path)
    source = str(path)
    kind = _format_of(text, source)
    options = {"robots": robots, "depots": depots, "max_tasks": max_tasks, "max_distance": max_distance,
               "discount": discount, "distance_unit": distance_unit}
    if kind == PROBLEM_FORMAT:
        given = [name for name, value in {**options, "real_distances": real_distances}.items() if value is not None]
        if given:
            raise InputError(f"{source}: an {PROBLEM_FORMAT} file holds its robots, tasks and limits; "
                             f"{', '.join(given)} cannot be given")
        return load_problem(path)
    if kind == "mtsp":
        nodes = parse_mtsp(text, source, real=real_distances is not False)
    else:
        nodes = parse_tsplib(text, source, real=bool(real_distances))
    return problem_from_nodes(nodes, **options)


def write_problem(problem: Problem, out: str | Path) -> Path:
    """Write ``problem`` as an ``mrtpp-problem/1`` file (:func:`mrtpp.core.problem.problem_to_dict`); returns ``out``.

    Raises
    ------
    InputError
        The file cannot be written.
    """
    out = Path(out)
    try:
        out.write_text(json.dumps(problem_to_dict(problem)))
    except OSError as err:
        raise InputError(f"{out}: cannot write ({err.strerror or err})") from None
    return out


def convert(path: str | Path, out: str | Path, **options) -> Problem:
    """Read ``path`` with :func:`read_instance` (``options`` are its keywords) and write it to ``out`` as
    ``mrtpp-problem/1``; returns the problem, which :func:`mrtpp.core.problem.load_problem` reads back equal."""
    problem = read_instance(path, **options)
    write_problem(problem, out)
    return problem
