"""Instance files of other formats as MRTPP problems, one job per module; callers import from ``mrtpp.sources.formats``.

- :mod:`mrtpp.sources.formats.read`: the :class:`FileFormat` a registered format is, and :func:`read_instance`,
  the one entry point, which tells the registered formats apart; :func:`convert` and :func:`write_problem`
  write an ``mrtpp-problem/1`` file.
- :mod:`mrtpp.sources.formats.problem`: the ``mrtpp-problem/1`` file as a registered format.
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
from mrtpp.sources.formats.read import (FileFormat, convert, file_formats, instance_format, problem_suffixes,
                                        read_instance, read_problem, write_problem)

__all__ = [
    "FileFormat", "LiteratureInstance", "NodeInstance", "best_published", "convert", "file_formats",
    "instance_format", "literature_instance", "literature_instances", "literature_problem", "problem_from_nodes",
    "problem_suffixes", "read_instance", "read_problem", "write_problem",
]
