"""One entry point for every instance file mrtpp reads, and the converter to ``mrtpp-problem/1``.

Each file format is a registered :class:`FileFormat` (:data:`mrtpp.core.registry.FILE_FORMATS`, or a
plug-in of ``MRTPP_FORMATS`` or entry-point group ``mrtpp.formats``): its ``sniff`` tells from a file's
text whether the file is in it and its ``read`` makes the :class:`~mrtpp.core.problem.Problem`. A file is
in the first format whose ``sniff`` accepts it, the built-in ones first: a JSON object is an
``mrtpp-problem/1`` file (:mod:`mrtpp.sources.formats.problem`), a first line ``NAME EUC_2D m`` the
min-max mTSP text format (:mod:`mrtpp.sources.formats.mtsp`), a first line with a TSPLIB keyword
(``NAME :``, ``TYPE :``, ...) a TSPLIB file (:mod:`mrtpp.sources.formats.tsplib`). A file whose name ends
in ``.gz`` is read through gzip, as TSPLIB distributes its files. :func:`read_instance` reads any of
them, for ``mrtpp plan``, ``mrtpp bounds`` and a grid's problem files; :func:`convert` writes any of them
as an ``mrtpp-problem/1`` file (``mrtpp convert``).
"""

from __future__ import annotations

import gzip
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from mrtpp.core import registry
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem, problem_to_dict

READ_OPTIONS = ("robots", "depots", "real_distances", "max_tasks", "max_distance", "discount", "distance_unit")
"""Every option :func:`read_instance` takes; a format declares those it reads (:attr:`FileFormat.options`)."""


@dataclass(frozen=True)
class FileFormat:
    """One instance file format: what a registered format entry is (any object with these attributes).

    Attributes
    ----------
    name : the format's name, e.g. ``tsplib`` (:func:`instance_format`).
    description : how an error names a file of it, e.g. ``a TSPLIB file``.
    suffixes : the file-name endings a grid lists in a problem folder, e.g. ``(".tsp", ".tsp.gz")``.
    options : the options of :data:`READ_OPTIONS` its ``read`` takes; giving another is an error.
    sniff : ``sniff(path, text) -> bool``, whether the file ``path`` with contents ``text`` is in this format.
    read : ``read(path, text, **options) -> Problem``, the problem in the file; an :class:`InputError`
        naming the file (and the line) when it is malformed.
    """

    name: str
    description: str
    suffixes: tuple[str, ...]
    options: frozenset[str]
    sniff: Callable[[Path, str], bool]
    read: Callable[..., Problem]


def first_line(text: str) -> str:
    """The first line of ``text`` that is not blank (``""`` when there is none), as most formats sniff it."""
    return next((line for line in text.splitlines() if line.strip()), "")


def file_formats() -> dict[str, Any]:
    """Every registered format, by name, in the order files are sniffed (the built-in ones first)."""
    return registry.formats.loaded()


def problem_suffixes() -> tuple[str, ...]:
    """Every registered format's file-name endings: what a grid's problem folder lists."""
    return tuple(dict.fromkeys(suffix for fmt in file_formats().values() for suffix in fmt.suffixes))


def read_text(path: Path) -> str:
    """The text of ``path``, through gzip when its name ends in ``.gz``; an :class:`InputError` naming it."""
    try:
        if path.name.endswith(".gz"):
            with gzip.open(path, "rt") as stream:
                return stream.read()
        return path.read_text()
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    except (UnicodeDecodeError, EOFError):
        raise InputError(f"{path}: not a text file") from None


def format_of(path: Path, text: str) -> Any:
    """The first registered format whose ``sniff`` accepts ``path``; :class:`InputError` when none does."""
    formats = list(file_formats().values())
    for fmt in formats:
        if fmt.sniff(path, text):
            return fmt
    expected = [fmt.description for fmt in formats]
    listed = ", ".join(expected[:-1]) + (" or " if len(expected) > 1 else "") + expected[-1]
    raise InputError(f"{path}: unknown format: expected {listed}")


def instance_format(path: str | Path) -> str:
    """The name of the format the file ``path`` is in (module docstring).

    Raises
    ------
    InputError
        The file cannot be read, or it is in none of the formats.
    """
    path = Path(path)
    return format_of(path, read_text(path)).name


def read_instance(path: str | Path, *, robots: int | None = None, depots: int | Sequence[int] | None = None,
                  real_distances: bool | None = None, max_tasks: int | Sequence[int] | None = None,
                  max_distance: float | Sequence[float] | None = None, discount: float | None = None,
                  distance_unit: float | None = None) -> Problem:
    """The :class:`~mrtpp.core.problem.Problem` in a file of any registered format.

    The options place robots on a TSPLIB or mTSP file's nodes (see
    :func:`mrtpp.sources.formats.nodes.problem_from_nodes`), which names the problem ``<NAME>-m<robots>``;
    an ``mrtpp-problem/1`` file holds all of that itself and takes none of them.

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
        :func:`~mrtpp.sources.formats.mtsp.parse_mtsp`, :func:`~mrtpp.core.problem.load_problem`), options that
        the format does not take or that do not fit the file.
    """
    path = Path(path)
    text = read_text(path)
    fmt = format_of(path, text)
    options = {"robots": robots, "depots": depots, "real_distances": real_distances, "max_tasks": max_tasks,
               "max_distance": max_distance, "discount": discount, "distance_unit": distance_unit}
    given = {name: value for name, value in options.items() if value is not None}
    refused = [name for name in given if name not in fmt.options]
    if refused:
        taken = ", ".join(name for name in READ_OPTIONS if name in fmt.options) or "none of them"
        raise InputError(f"{path}: {', '.join(refused)} cannot be given: {fmt.name} files take {taken}")
    return fmt.read(path, text, **given)


def read_problem(path: str | Path, options: dict) -> Problem:
    """The problem in ``path`` read with those of ``options`` its format takes (a grid's ``read`` options
    apply to the files of the formats that take them, an ``mrtpp-problem/1`` file holding its own)."""
    path = Path(path)
    text = read_text(path)
    fmt = format_of(path, text)
    return fmt.read(path, text, **{name: value for name, value in options.items() if name in fmt.options})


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
