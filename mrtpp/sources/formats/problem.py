"""The ``mrtpp-problem/1`` file as a registered format: a JSON object with points, matrices and limits.

The file holds its robots, tasks and limits itself, so it takes no reading option; it is read by
:func:`mrtpp.core.problem.load_problem` (``docs/formats.md``).
"""

from __future__ import annotations

from pathlib import Path

from mrtpp.core.problem import PROBLEM_FORMAT, Problem, load_problem
from mrtpp.sources.formats.read import FileFormat, first_line


def sniff(path: Path, text: str) -> bool:
    """Whether the file's first non-blank line opens a JSON object."""
    return first_line(text).lstrip().startswith("{")


def read(path: Path, text: str) -> Problem:
    """The problem the file holds (:func:`~mrtpp.core.problem.load_problem`)."""
    return load_problem(path)


PROBLEM_FILE = FileFormat(PROBLEM_FORMAT, f"an {PROBLEM_FORMAT} JSON file", (".json",), frozenset(), sniff, read)
"""The registered format (:data:`mrtpp.core.registry.FILE_FORMATS`)."""
