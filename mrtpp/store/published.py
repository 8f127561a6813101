"""Published reference values of a grid's problems (the literature's best largest routes).

An instance source may offer published values of its problems (:func:`mrtpp.sources.base.declared`
``published``; a group of problem files names a CSV of them, ``published = { file, source }`` in its
scenario, :mod:`mrtpp.sources.files`). Each is keyed like a best-known solution, by the content of the
problem as the grid reads it (:func:`mrtpp.store.best_known.problem_digest`), so the registry and the
reports find it whatever the instance is called.
"""

from __future__ import annotations

from mrtpp.harness.config import BenchConfig
from mrtpp.sources.base import declared
from mrtpp.store.best_known import Published, problem_digest


def grid_published(config: BenchConfig) -> dict[str, Published]:
    """Every published value the grid's sources offer, by problem hash."""
    out = {}
    for source in (source for group in config.groups for source in group.sources):
        for value in declared(source, "published")():
            key = problem_digest(value.problem)
            out[key] = Published(key, value.problem.name, value.value_m, value.source, value.rounding_m)
    return out
