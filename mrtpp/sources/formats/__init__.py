"""Instance files of other formats as MRTPP problems, one job per module; callers import from ``mrtpp.sources.formats``.

- :mod:`mrtpp.sources.formats.read`: :func:`read_instance`, the one entry point, which tells TSPLIB, the min-max
  mTSP text format and ``mrtpp-problem/1`` apart; :func:`convert` and :func:`write_problem` write an
  ``mrtpp-problem/1`` file.
- :mod:`mrtpp.sources.formats.tsplib`: the TSPLIB reader (and why mrtpp has its own).
- :mod:`mrtpp.sources.formats.edge_weights`: TSPLIB's distance functions and explicit matrix layouts.
- :mod:`mrtpp.sources.formats.mtsp`: the text format of the min-max mTSP literature instances.
- :mod:`mrtpp.sources.formats.nodes`: a node instance of either text format, with robots placed on depot
  nodes, as a :class:`~mrtpp.core.problem.Problem`.
- :mod:`mrtpp.sources.formats.literature`: the shipped literature instances and their best published values.
"""

from mrtpp.sources.formats.literature import (
    LiteratureInstance,
    best_published,
    literature_instance,
    literature_instances,
    literature_problem,
)
from mrtpp.sources.formats.nodes import NodeInstance, problem_from_nodes
from mrtpp.sources.formats.read import FORMATS, convert, instance_format, read_instance, write_problem

__all__ = [
    "FORMATS", "LiteratureInstance", "NodeInstance", "best_published", "convert", "instance_format",
    "literature_instance", "literature_instances", "literature_problem", "problem_from_nodes", "read_instance",
    "write_problem",
]
