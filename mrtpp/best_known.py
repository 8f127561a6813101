"""Best-known solutions: the best feasible largest route ever found for an instance, with its routes.

An instance is identified by the content of what decides its answers: the three cost matrices and the
per-robot limits ``max_tasks`` and ``max_distance`` (:func:`problem_digest`), so two draws, two planners
or two maps never mix, and the same problem reached another way (a fixture, another folder) matches.
Every feasible run a benchmark stores is offered (:meth:`mrtpp.bench.store.ResultsStore.offer_best`);
``mrtpp best-known improve`` spends long budgets on the strongest anytime solvers to lower them. The store
keeps them; ``<results>/best-known.json`` (format ``mrtpp-best-known/1``) is their export, merged with
what the file already held, and is what a fresh clone starts from. The gap of a run to its best-known is
never negative: the best-known is the least feasible largest route of every stored run, its own included.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mrtpp.errors import InputError
from mrtpp.problem import Problem

BEST_KNOWN_FORMAT = "mrtpp-best-known/1"
BEST_KNOWN_FILE = "best-known.json"


def problem_digest(problem: Problem) -> str:
    """Content hash of ``problem``'s matrices (float64, metres) and per-robot limits."""
    digest = hashlib.sha256()
    for array in (problem.C_rt, problem.C_t, problem.C_tr, problem.max_distance):
        digest.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
        digest.update(b"|")
    digest.update(np.ascontiguousarray(problem.max_tasks, dtype=np.int64).tobytes())
    return digest.hexdigest()[:24]


@dataclass(frozen=True)
class BestKnown:
    """The best feasible solution known for one instance.

    Attributes
    ----------
    problem_hash : :func:`problem_digest` of the instance.
    instance : a readable name (``T200R50-t0`` on the large map by OVS, ...).
    max_distance_m : its largest route (recomputed by :func:`mrtpp.problem.evaluate` when found).
    routes : the routes, one list of task ids per robot.
    solver : the solver (and settings) that found it.
    found_at : UTC time, ISO 8601.
    """

    problem_hash: str
    instance: str
    max_distance_m: float
    routes: list
    solver: str
    found_at: str

    def better_than(self, other: "BestKnown | None") -> bool:
        """Shorter largest route; on a tie the earlier find stays."""
        return other is None or self.max_distance_m < other.max_distance_m


def merge(*tables: dict[str, BestKnown]) -> dict[str, BestKnown]:
    """The best entry per instance over several tables."""
    merged: dict[str, BestKnown] = {}
    for table in tables:
        for key, entry in table.items():
            if entry.better_than(merged.get(key)):
                merged[key] = entry
    return merged


def load_best_known(path: str | Path) -> dict[str, BestKnown]:
    """Read a ``best-known.json``; an absent file is an empty table.

    Raises
    ------
    InputError
        One line naming the file and the entry that is malformed.
    """
    path = Path(path)
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read best-known solutions ({err})") from None
    if not isinstance(data, dict) or data.get("format") != BEST_KNOWN_FORMAT or not isinstance(data.get("instances"), dict):
        raise InputError(f"{path}: expected an object with format '{BEST_KNOWN_FORMAT}' and 'instances'")
    table = {}
    for key, item in data["instances"].items():
        try:
            entry = BestKnown(problem_hash=key, **{k: item[k] for k in ("instance", "max_distance_m", "routes",
                                                                       "solver", "found_at")})
        except (KeyError, TypeError):
            raise InputError(f"{path}: instances.{key}: expected instance, max_distance_m, routes, solver, "
                             "found_at") from None
        if not (isinstance(entry.max_distance_m, (int, float)) and math.isfinite(entry.max_distance_m)):
            raise InputError(f"{path}: instances.{key}.max_distance_m: expected a finite length")
        table[key] = entry
    return table


def save_best_known(path: str | Path, table: dict[str, BestKnown]) -> Path:
    """Write ``table`` as ``mrtpp-best-known/1``, instances sorted by name; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = []
    for entry in sorted(table.values(), key=lambda e: (e.instance, e.problem_hash)):
        item = asdict(entry)
        item.pop("problem_hash")
        lines.append(f" {json.dumps(entry.problem_hash)}: {json.dumps(item)}")
    body = ",\n".join(lines)
    path.write_text(f'{{"format": "{BEST_KNOWN_FORMAT}", "instances": {{\n{body}\n}}}}\n')
    return path


def export(results_dir: str | Path, stored: dict[str, BestKnown]) -> dict[str, BestKnown]:
    """Merge ``stored`` (a store's best-known) into ``<results_dir>/best-known.json``; return the merge."""
    path = Path(results_dir) / BEST_KNOWN_FILE
    merged = merge(load_best_known(path), stored)
    if merged:
        save_best_known(path, merged)
    return merged
