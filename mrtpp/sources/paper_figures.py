"""The paper's published figures: the one reader of the data files in ``mrtpp/scenarios/paper/``.

The paper's Table I (Section V-B, ``table1.csv``), Fig. 3 (Section V-A, ``fig3.csv``) and the few facts
the figures rest on (``facts.toml``: which of Table I's methods is the proposed one and which the claims
of Section V-B name, Fig. 3's time limit) are data, not code; every module that needs one of them asks
here. The packaged files are read once and cached; the tables are handed out as copies, so a caller may change its own.

This module belongs to the core: it imports neither :mod:`mrtpp.harness`, :mod:`mrtpp.experiments` nor :mod:`mrtpp.report`.
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError

PAPER_DIR = SCENARIO_DIR / "paper"
"""The folder of the paper's data files (package data)."""

TABLE1_FIELDS = {"group": str, "instance": str, "solver": str, "time_s_mean": float, "time_s_std": float,
                 "dist_km_mean": float, "dist_km_std": float}
FIG3_FIELDS = {"env": str, "planner": str, "time_ms_mean": float, "length_m_mean": float}


def read_paper_csv(path: str | Path, fields: dict[str, type]) -> pd.DataFrame:
    """A paper data file with exactly ``fields`` as columns, numbers checked; InputError names the row."""
    path = Path(path)
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, pd.errors.ParserError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read ({err})") from None
    missing = [name for name in fields if name not in frame.columns]
    if missing:
        raise InputError(f"{path}: missing column '{missing[0]}'")
    frame = frame[list(fields)].copy()
    for name, kind in fields.items():
        if kind is not float:
            continue
        values = pd.to_numeric(frame[name], errors="coerce")
        bad = np.flatnonzero(~np.isfinite(values.to_numpy(dtype=np.float64)) | (values < 0).to_numpy())
        if len(bad):
            raise InputError(f"{path}: row {bad[0] + 2}: '{name}' must be a non-negative number, "
                             f"got '{frame[name].iloc[bad[0]]}'")
        frame[name] = values.astype(np.float64)
    return frame


@lru_cache(maxsize=None)
def _packaged(name: str) -> pd.DataFrame:
    """The packaged ``table1.csv`` or ``fig3.csv``, read once."""
    return read_paper_csv(PAPER_DIR / name, TABLE1_FIELDS if name == "table1.csv" else FIG3_FIELDS)


def table1(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's Table I (Section V-B): one row per group, instance and solver (our solver names), in file order.

    Columns ``group, instance, solver, time_s_mean, time_s_std, dist_km_mean, dist_km_std`` (seconds,
    kilometres). ``path`` defaults to ``mrtpp/scenarios/paper/table1.csv`` (cached).
    """
    return read_paper_csv(path, TABLE1_FIELDS) if path else _packaged("table1.csv").copy()


def fig3(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's Fig. 3 (Section V-A): ``env, planner, time_ms_mean, length_m_mean`` (ms, metres), in file order.

    ``path`` defaults to ``mrtpp/scenarios/paper/fig3.csv`` (cached).
    """
    return read_paper_csv(path, FIG3_FIELDS) if path else _packaged("fig3.csv").copy()


@lru_cache(maxsize=None)
def _facts() -> dict:
    """``facts.toml``, read once."""
    path = PAPER_DIR / "facts.toml"
    try:
        return tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read ({err})") from None


def _fact(section: str, key: str, kind: type):
    """One value of ``facts.toml``, of type ``kind``; InputError names the file and the key."""
    value = _facts().get(section, {}).get(key)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind):
        raise InputError(f"{PAPER_DIR / 'facts.toml'}: [{section}] '{key}' must be a {kind.__name__}")
    return value


def table1_solvers() -> tuple[str, ...]:
    """Table I's methods under our names, in the table's order."""
    return tuple(dict.fromkeys(_packaged("table1.csv")["solver"]))


def proposed_solver() -> str:
    """Our name of the paper's proposed method (Table I's "Proposed")."""
    return _fact("table1", "proposed", str)


def claim_solver(key: str) -> str:
    """Our name of a method the claims of Section V-B name: ``lrca`` or ``cbba`` (``facts.toml``)."""
    return _fact("table1", key, str)


def claim_solvers(key: str) -> tuple[str, ...]:
    """Our names of the methods a claim of Section V-B lists, in its order: ``slow`` (OR-Tools and LKH3,
    over 100 s) or ``ranking`` (the order by largest route, the proposed method first; ``facts.toml``)."""
    names = _fact("table1", key, list)
    if not all(isinstance(name, str) for name in names):
        raise InputError(f"{PAPER_DIR / 'facts.toml'}: [table1] '{key}' must be a list of solver names")
    return tuple(names)


@lru_cache(maxsize=None)
def _table1_times() -> dict[tuple[str, str], float]:
    """Table I's mean time [s] per (instance, solver); of an instance listed in both groups, its first row."""
    times: dict[tuple[str, str], float] = {}
    for row in _packaged("table1.csv").itertuples():
        times.setdefault((row.instance, row.solver), float(row.time_s_mean))
    return times


def table1_mean_time_s(instance: str, solver: str) -> float | None:
    """The paper's mean solve time [s] of ``solver`` (our name) on ``instance``; None when Table I lacks it.

    T200R50 is in both of Table I's groups, from separate draws: its first row (group "Fixed Number of
    Tasks") answers.
    """
    return _table1_times().get((instance, solver))


def fig3_planners() -> tuple[str, ...]:
    """Fig. 3's planners under our names, in the file's order."""
    return tuple(dict.fromkeys(_packaged("fig3.csv")["planner"]))


def fig3_means() -> dict[tuple[str, str], tuple[float, float]]:
    """Fig. 3: (mean time [ms], mean length [m]) per (map, planner), 1,000 queries each (a fresh dict)."""
    return {(row.env, row.planner): (float(row.time_ms_mean), float(row.length_m_mean))
            for row in _packaged("fig3.csv").itertuples()}


def fig3_time_limit_ms() -> float:
    """Fig. 3's time limit per query [ms]: a paper time at this value is a timeout on every query."""
    return _fact("fig3", "time_limit_ms", float)
