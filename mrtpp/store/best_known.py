"""Best-known solutions: the best feasible largest route ever found for an instance, with its routes.

An instance is identified by the content of what decides its answers: the three cost matrices and the
per-robot limits ``max_tasks`` and ``max_distance`` (:func:`problem_digest`), so two draws, two planners
or two maps never mix, and the same problem reached another way (a fixture, another folder) matches.
Every feasible run a benchmark stores is offered (:meth:`mrtpp.store.results.ResultsStore.offer_best`);
``mrtpp best-known improve`` spends long budgets on the strongest anytime solvers to lower them. Each
store keeps its own table as the record of what its runs found.

There is one registry for every results folder, a ``mrtpp-best-known/1`` file (:func:`registry_path`):
``--best-known FILE`` on the command line, else the environment variable ``MRTPP_BEST_KNOWN``, else
``results/best-known.json`` under the current directory (the repository's committed registry when run
from the checkout, like every other default path of the command line). Every command that stores runs or
builds reports merges its store's table into it (:func:`offer_to_registry`) and takes the gaps from the
merge, so two grids, or two results folders, over the same draw use the same best-known. The gap of a
run to its best-known is never negative: the best-known is the least feasible largest route of every
run offered, its own included.

The registry also holds published values (:class:`Published`: the best largest route a publication
reports, without routes, e.g. for the literature's min-max mTSP instances), in its ``published``
object. Reports measure the gap to the best-known against the shorter of the two
(:func:`reference_lengths`) and name the runs that beat a published value.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
from collections import Counter
from collections.abc import Iterable
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem

BEST_KNOWN_FORMAT = "mrtpp-best-known/1"
BEST_KNOWN_FILE = "best-known.json"
REGISTRY_ENV = "MRTPP_BEST_KNOWN"
DEFAULT_REGISTRY = Path("results") / BEST_KNOWN_FILE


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
    max_distance_m : its largest route (recomputed by :func:`mrtpp.core.problem.evaluate` when found).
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


@dataclass(frozen=True)
class Published:
    """The best largest route a publication reports for one instance: a reference without routes.

    Attributes
    ----------
    problem_hash : :func:`problem_digest` of the instance as mrtpp reads it.
    instance : its name in the literature (``mtsp51-m3``).
    max_distance_m : the published largest route, in the instance's length unit.
    source : where it was published.
    rounding : half the last digit it was published with (0.005 for 159.57): a run counts as ahead of
        it only when shorter by more than that.
    """

    problem_hash: str
    instance: str
    max_distance_m: float
    source: str
    rounding: float = 0.0

    def beaten_by(self, largest_m: float) -> bool:
        """Whether a largest route of ``largest_m`` is ahead of the published value, beyond its rounding."""
        return largest_m < self.max_distance_m - self.rounding


def reference_lengths(best_known: dict[str, BestKnown], published: dict[str, Published]) -> dict[str, float]:
    """Per problem hash, the shorter of the best-known and the published largest route: the reference a
    gap to the best-known is measured against (a published value may be ahead of every run of ours)."""
    lengths = {key: entry.max_distance_m for key, entry in best_known.items()}
    for key, entry in published.items():
        lengths[key] = min(lengths.get(key, math.inf), entry.max_distance_m)
    return lengths


def merge(*tables: dict[str, BestKnown]) -> dict[str, BestKnown]:
    """The best entry per instance over several tables."""
    merged: dict[str, BestKnown] = {}
    for table in tables:
        for key, entry in table.items():
            if entry.better_than(merged.get(key)):
                merged[key] = entry
    return merged


def _registry_data(path: Path) -> dict:
    """The parsed registry file (``{}`` when absent); one line naming it when it is not a JSON object."""
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{path}: cannot read best-known solutions ({err})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected an object with format '{BEST_KNOWN_FORMAT}' and 'instances'")
    return data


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
    data = _registry_data(path)
    if data.get("format") != BEST_KNOWN_FORMAT or not isinstance(data.get("instances"), dict):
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


def _lines(entries) -> str:
    lines = []
    for entry in sorted(entries, key=lambda e: (e.instance, e.problem_hash)):
        item = asdict(entry)
        item.pop("problem_hash")
        lines.append(f" {json.dumps(entry.problem_hash)}: {json.dumps(item)}")
    return ",\n".join(lines)


def save_best_known(path: str | Path, table: dict[str, BestKnown], published: dict[str, Published] | None = None
                    ) -> Path:
    """Write ``table`` (and any ``published`` values) as ``mrtpp-best-known/1``, instances sorted by name;
    return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = f'{{"format": "{BEST_KNOWN_FORMAT}", "instances": {{\n{_lines(table.values())}\n}}'
    if published:
        text += f', "published": {{\n{_lines(published.values())}\n}}'
    path.write_text(text + "}\n")
    return path


def load_published(path: str | Path) -> dict[str, Published]:
    """The published values of a registry file (its ``published`` object; none when absent).

    Raises
    ------
    InputError
        One line naming the file and the entry that is malformed.
    """
    path = Path(path)
    items = _registry_data(path).get("published", {})
    if not isinstance(items, dict):
        raise InputError(f"{path}: 'published' must be an object of published values")
    table = {}
    for key, item in items.items():
        try:
            entry = Published(problem_hash=key, **{k: item[k] for k in ("instance", "max_distance_m", "source")},
                              rounding=float(item.get("rounding", 0.0)))
        except (KeyError, TypeError):
            raise InputError(f"{path}: published.{key}: expected instance, max_distance_m, source") from None
        if not (isinstance(entry.max_distance_m, (int, float)) and math.isfinite(entry.max_distance_m)):
            raise InputError(f"{path}: published.{key}.max_distance_m: expected a finite length")
        table[key] = entry
    return table


def registry_path(option: str | Path | None = None) -> Path:
    """The best-known registry: ``option`` (``--best-known FILE``), else ``$MRTPP_BEST_KNOWN``, else
    :data:`DEFAULT_REGISTRY` (``results/best-known.json`` under the current directory)."""
    if option is not None and str(option) != "":
        return Path(option)
    return Path(os.environ.get(REGISTRY_ENV) or DEFAULT_REGISTRY)


@contextmanager
def _locked_folder(folder: Path):
    """Hold an exclusive lock on ``folder`` (the registry's), so two commands never merge at once."""
    handle = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)


def offer_to_registry(stored: dict[str, BestKnown], registry: str | Path | None = None,
                      published: dict[str, Published] | None = None) -> dict[str, BestKnown]:
    """Merge ``stored`` (a store's best-known table) into the registry, and ``published`` values into its
    published ones (a value for an instance already held is replaced); return the merged best-knowns.

    The registry file (:func:`registry_path` of ``registry``) is rewritten only when the merge differs from
    what it held, atomically and under a lock of its folder, so commands on other results folders may
    offer at the same time.

    Raises
    ------
    InputError
        The registry is a folder, cannot be created, or is malformed (one line naming it).
    """
    path = registry_path(registry)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; the best-known registry is a file (--best-known FILE or "
                         f"{REGISTRY_ENV})")
    if not stored and not published and not path.exists():
        return {}  # nothing to offer and nothing held: no folder is created
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"{path}: cannot create the best-known registry's folder ({err})") from None
    with _locked_folder(path.parent):
        held, held_published = load_best_known(path), load_published(path)
        merged = merge(held, stored)
        merged_published = {**held_published, **(published or {})}
        if (merged or merged_published) and (merged != held or merged_published != held_published):
            temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            try:
                save_best_known(temporary, merged, merged_published)
                os.replace(temporary, path)
            except OSError as err:
                raise InputError(f"{path}: cannot write the best-known registry ({err})") from None
            finally:
                temporary.unlink(missing_ok=True)
    return merged


def registry_with(stored: dict[str, BestKnown], registry: str | Path | None = None) -> dict[str, BestKnown]:
    """The registry (:func:`registry_path` of ``registry``) merged with ``stored``; nothing is written."""
    return merge(load_best_known(registry_path(registry)), stored)


def registry_published(registry: str | Path | None = None) -> dict[str, Published]:
    """The published values the registry (:func:`registry_path` of ``registry``) holds."""
    return load_published(registry_path(registry))


def solver_of(entry: BestKnown) -> str:
    """The solver label of ``entry`` without its settings (``auction-ls {"budget_s": 10.0}`` -> ``auction-ls``)."""
    return entry.solver.split(" ", 1)[0]


def found_by(table: dict[str, BestKnown], keys: Iterable[str]) -> Counter:
    """How many of the draws ``keys`` have their best-known in ``table`` from each solver label."""
    return Counter(solver_of(table[key]) for key in set(keys) if key in table)


def attribution_line(table: dict[str, BestKnown], keys: Iterable[str], what: str = "this grid's",
                     reached: int | None = None) -> str:
    """One sentence: who found the best-known solutions of the draws ``keys`` (most first).

    ``reached`` is how many of them a run of the grid itself matches (said when given), e.g. ``Best-known
    solutions of this grid's 170 draws: found by auction-ls 164, ortools-minmax 4, lkh3-minmax 2; 169
    reached by a run of this grid.``
    """
    keys = set(keys)
    counts = found_by(table, keys)
    known = sum(counts.values())
    text = f"Best-known solutions of {what} {len(keys)} draw{'' if len(keys) == 1 else 's'}: "
    text += ("found by " + ", ".join(f"{name} {n}" for name, n in sorted(counts.items(), key=lambda i: (-i[1], i[0])))
             if counts else "none known")
    if counts and known < len(keys):
        text += f"; none known for {len(keys) - known}"
    if reached is not None and counts:
        text += f"; {reached} reached by a run of this grid"
    return text + "."
