"""Our runs next to the paper's published figures, and the paper's claims checked on our numbers.

The paper's Table I (Section V-B) and Fig. 3 (Section V-A) are data files in ``mrtpp/scenarios/paper/``,
read through :mod:`mrtpp.sources.paper_figures`.
For a task grid whose instances include Table I's, :func:`write_table1_vs_paper` writes
``<grid>-vs-paper.csv`` (per instance and solver: the paper's time and largest route, ours, the
ratios ours / paper, and whether our mean lies beyond the paper's std) and ``<grid>-vs-paper.md`` (the
same, after the claims of Section V-B evaluated on our table, each marked **holds**, **does not hold**
or *not checked*, and per solver the instances beyond the paper's std). :func:`write_paths_vs_paper`
does the same for the Fig. 3 summary of ``mrtpp reproduce paths`` (``paths-vs-paper.*``).

Only what both sides have is compared: the instances (maps) and solvers (planners) of our run that the
paper reports; the rest is named in the markdown. The paper reports T200R50 in both groups, from
separate draws; one of our rows is set against the paper's row of the same group, or against both
when its group is not one of the paper's (``mrtpp bench T200R50``).

The claims compare our own solvers with each other, so they do not depend on the machine; the ratios
to the paper's figures do (and, for Fig. 3, on the maps: the built-in maps are not the paper's).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mrtpp.sources import paper_figures
from mrtpp.sources.paper_figures import PAPER_DIR  # the paper's data folder, for callers of this module
from mrtpp.core.files import output_path
from mrtpp.sources.scenario import spec_size

_proposed = paper_figures.proposed_solver
"""Our name of the paper's proposed method (Table I's "Proposed"), read on first use."""


def _lrca() -> str:
    """Our name of LRCA, which the claims set the proposed method beside (``facts.toml``)."""
    return paper_figures.claim_solver("lrca")

_PAPER_NAMES = {"PROPOSED": paper_figures.proposed_solver, "PAPER_SOLVERS": paper_figures.table1_solvers,
                "PAPER_PLANNERS": paper_figures.fig3_planners}
"""The names this module offers its callers for what the paper's data files say, each read when first asked
for (not when the module is imported): our name of the proposed method (Table I's "Proposed"), Table I's
methods and Fig. 3's planners under our names."""


def __getattr__(name: str):
    """``PROPOSED``, ``PAPER_SOLVERS`` or ``PAPER_PLANNERS`` (:data:`_PAPER_NAMES`), read when asked for."""
    if name in _PAPER_NAMES:
        return _PAPER_NAMES[name]()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

GRID_PLANNERS = ("astar", "jps", "neural-astar")
"""The Fig. 3 planners that search a grid (the paper's resolutions 0.25 / 0.5 / 5 m)."""

NEARLY_TWOFOLD = 1.5
"""Least LRCA / proposed time ratio read as "nearly twofold" (the paper's own T500R50 ratio: 1.81)."""

SLOW_S = 100.0
"""The paper: "the solving times of OR-Tools and LKH3 solvers exceed 100 s" as the scale grows."""

FIXED_TASKS, FIXED_ROBOTS = 200, 50
"""The two series of Table I: 200 tasks with 20 to 100 robots, and 50 robots with 150 to 500 tasks."""

MIN_SERIES = 3
"""Fewest instances of a series for a trend claim to be checked."""

SAME_KM = 1e-6
"""Largest-route means closer than this (1 mm) count as equal."""

TABLE1_VS_COLUMNS = ["group", "instance", "solver", "paper_group", "trials", "paper_time_s_mean",
                     "paper_time_s_std", "time_s_mean", "time_s_std", "time_ratio", "paper_dist_km_mean",
                     "paper_dist_km_std", "dist_km_mean", "dist_km_std", "dist_ratio", "time_beyond_std",
                      "dist_beyond_std", "failures", "infeasible"]
FIG3_VS_COLUMNS = ["env", "planner", "tests", "paper_time_ms_mean", "time_ms_mean", "time_ratio",
                   "paper_length_m_mean", "length_m_mean", "length_ratio", "failures"]


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and what our run says about it.

    Attributes
    ----------
    statement : the claim, in our words, with where the paper makes it.
    holds : True or False as our numbers decide; None when the run lacks what the claim needs.
    evidence : the numbers behind the verdict (ours, and the paper's where they help).
    """

    statement: str
    holds: bool | None
    evidence: str

    def __post_init__(self):
        if self.holds is not None:
            object.__setattr__(self, "holds", bool(self.holds))

    @property
    def verdict(self) -> str:
        """``holds``, ``does not hold`` or ``not checked``."""
        return {True: "holds", False: "does not hold", None: "not checked"}[self.holds]

    def markdown(self) -> str:
        """One list item: the verdict (bold unless not checked), the statement, the evidence."""
        mark = f"*{self.verdict}*" if self.holds is None else f"**{self.verdict}**"
        return f"- {mark}: {self.statement} {self.evidence}"


# ----------------------------------------------------------------------------------------------------
# The paper's figures


def load_paper_table1(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's Table I (Section V-B): one row per group, instance and solver (our solver names).

    Columns ``group, instance, solver, time_s_mean, time_s_std, dist_km_mean, dist_km_std`` (seconds,
    kilometres). ``path`` defaults to ``mrtpp/scenarios/paper/table1.csv``
    (:func:`mrtpp.sources.paper_figures.table1`).
    """
    return paper_figures.table1(path)


def load_paper_fig3(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's Fig. 3 (Section V-A): ``env, planner, time_ms_mean, length_m_mean`` (ms, metres).

    ``path`` defaults to ``mrtpp/scenarios/paper/fig3.csv`` (:func:`mrtpp.sources.paper_figures.fig3`).
    """
    return paper_figures.fig3(path)


# ----------------------------------------------------------------------------------------------------
# Table I


def _failures(row) -> int:
    """Timed-out and crashed runs of one summary row."""
    return int(row.timeouts) + int(row.crashes)


def _beyond(ours: float, paper_mean: float, paper_std: float) -> int:
    """+1 / -1 when our mean is above / below the paper's by more than the paper's std, else 0."""
    if not (np.isfinite(ours) and np.isfinite(paper_mean)) or abs(ours - paper_mean) <= paper_std:
        return 0
    return 1 if ours > paper_mean else -1


def compare_table1(table: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    """Our summary (:func:`mrtpp.report.tables.summarise`) beside the paper's Table I.

    One row per our (group, instance, solver) and matching paper row (columns
    :data:`TABLE1_VS_COLUMNS`); ``time_ratio`` and ``dist_ratio`` are ours / paper;
    ``time_beyond_std`` and ``dist_beyond_std`` are +1 (-1) where our mean is above (below) the
    paper's by more than the paper's std, else 0. Rows of ours the paper lacks are left out.
    """
    rows = []
    for r in table.itertuples():
        candidates = paper[(paper["instance"] == r.instance) & (paper["solver"] == r.solver)]
        same_group = candidates[candidates["group"] == r.group]
        for p in (same_group if not same_group.empty else candidates).itertuples():
            rows.append({
                "group": r.group, "instance": r.instance, "solver": r.solver, "paper_group": p.group,
                "trials": int(r.trials), "paper_time_s_mean": p.time_s_mean, "paper_time_s_std": p.time_s_std,
                "time_s_mean": r.time_s_mean, "time_s_std": r.time_s_std,
                "time_ratio": r.time_s_mean / p.time_s_mean if p.time_s_mean > 0 else np.nan,
                "paper_dist_km_mean": p.dist_km_mean, "paper_dist_km_std": p.dist_km_std,
                "dist_km_mean": r.dist_km_mean, "dist_km_std": r.dist_km_std,
                "dist_ratio": r.dist_km_mean / p.dist_km_mean if p.dist_km_mean > 0 else np.nan,
                "time_beyond_std": _beyond(r.time_s_mean, p.time_s_mean, p.time_s_std),
                "dist_beyond_std": _beyond(r.dist_km_mean, p.dist_km_mean, p.dist_km_std),
                "failures": _failures(r), "infeasible": int(r.infeasible),
            })
    return pd.DataFrame(rows, columns=TABLE1_VS_COLUMNS)


def _instances(table: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """(instance, its rows indexed by solver) per (group, instance) of ``table``, in table order."""
    indexed = table.set_index("solver")
    return [(instance, part) for (_, instance), part in indexed.groupby(["group", "instance"], sort=False)]


def _seconds(value: float) -> str:
    return f"{value * 1000:.3g} ms" if value < 1 else f"{value:.4g} s"


def _span(values: pd.Series) -> str:
    """``a to b`` seconds, or one value when all are equal."""
    low, high = _seconds(values.min()), _seconds(values.max())
    return low if low == high else f"{low} to {high}"


def _count(n: int, noun: str) -> str:
    """``1 instance``, ``3 instances``."""
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _listed(items: list[str], limit: int = 6) -> str:
    """The first ``limit`` items joined by semicolons, then how many more."""
    shown = "; ".join(items[:limit])
    return shown + (f"; and {len(items) - limit} more" if len(items) > limit else "")


def _missing(table: pd.DataFrame, solvers: tuple[str, ...]) -> str | None:
    """None when every one of ``solvers`` is in ``table``, else the reason a claim is not checked."""
    absent = [name for name in solvers if name not in set(table["solver"])]
    return ", ".join(f"`{name}`" for name in absent) + " not in this run." if absent else None


def _fastest(table: pd.DataFrame) -> list[tuple[str, str, float, float]]:
    """Per instance: (instance, fastest paper solver, its mean time, the proposed method's mean time).

    A tie counts for the proposed method (the paper rounds to 10 ms and bolds it on a tie).
    """
    found = []
    for instance, part in _instances(table):
        part = part[part.index.isin(paper_figures.table1_solvers())]
        if _proposed() in part.index:
            own = part.loc[_proposed(), "time_s_mean"]
            best = part["time_s_mean"].idxmin()
            found.append((instance, _proposed() if own <= part.loc[best, "time_s_mean"] else best,
                          part.loc[best, "time_s_mean"], own))
    return found


def _claim_fastest(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("The proposed method is the fastest on every instance (Table I; the text says \"in the "
                 "majority of instances\").")
    found = _fastest(table)
    if not found:
        return Claim(statement, None, f"`{_proposed()}` not in this run.")
    others = [f"{instance}: `{name}` {_seconds(best)} against {_seconds(own)}"
              for instance, name, best, own in found if name != _proposed()]
    in_paper = _fastest(paper[paper["instance"].isin(table["instance"])])
    paper_wins = sum(name == _proposed() for _, name, _, _ in in_paper)
    evidence = (f"Fastest of the paper's methods on {len(found) - len(others)} of {len(found)} instances"
                + (f"; not on {_listed(others)}" if others else "")
                + f". Paper, same instances: fastest on {paper_wins} of {len(in_paper)}.")
    return Claim(statement, not others, evidence)


def _clean(part: pd.DataFrame) -> pd.DataFrame:
    """The rows whose every run finished in time and was feasible."""
    return part[(part["timeouts"] + part["crashes"] + part["infeasible"]) == 0]


def _claim_least_route(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("The proposed method has the least largest route on every instance, or is within the "
                 "paper's std of it (Table I, Section V-B: \"the proposed method and the LRCA algorithm "
                 "achieve the best results in all cases\"); among the paper's methods whose every run was "
                 "feasible.")
    checked, misses = 0, []
    for instance, part in _instances(table):
        if _proposed() not in part.index:
            continue
        checked += 1
        own = part.loc[_proposed()]
        clean = _clean(part[part.index.isin(paper_figures.table1_solvers())])
        if _proposed() not in clean.index:
            misses.append(f"{instance}: `{_proposed()}` had {_failures(own)} failed and {int(own.infeasible)} "
                          f"infeasible runs")
            continue
        others = clean.drop(index=_proposed())
        if others.empty:
            continue
        std = paper.loc[(paper["instance"] == instance) & (paper["solver"] == _proposed()), "dist_km_std"]
        tolerance_km = float(std.max()) if not std.empty else 0.0
        best = others["dist_km_mean"].idxmin()
        if own.dist_km_mean > others.loc[best, "dist_km_mean"] + tolerance_km:
            misses.append(f"{instance}: `{best}` {others.loc[best, 'dist_km_mean']:.2f} km against "
                          f"{own.dist_km_mean:.2f} km (paper std {tolerance_km:.2f})")
    if not checked:
        return Claim(statement, None, f"`{_proposed()}` not in this run.")
    evidence = (f"Least (within the paper's std) on {checked - len(misses)} of {checked} instances"
                + (f"; not on {_listed(misses)}." if misses else "."))
    return Claim(statement, not misses, evidence)


def _speedups(table: pd.DataFrame) -> dict[str, float]:
    """LRCA's mean time over the proposed method's, per instance that has both."""
    ratios = {}
    for instance, part in _instances(table):
        if {_lrca(), _proposed()} <= set(part.index) and part.loc[_proposed(), "time_s_mean"] > 0:
            ratios[instance] = part.loc[_lrca(), "time_s_mean"] / part.loc[_proposed(), "time_s_mean"]
    return ratios


def _claim_twofold(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = (f"At T500R50 the proposed method is nearly twice as fast as LRCA (Section V-B, \"nearly "
                 f"twofold\"; read as a time ratio of at least {NEARLY_TWOFOLD:g}).")
    ours, theirs = _speedups(table).get("T500R50"), _speedups(paper).get("T500R50")
    if ours is None:
        return Claim(statement, None, f"T500R50 with both `{_lrca()}` and `{_proposed()}` not in this run.")
    return Claim(statement, ours >= NEARLY_TWOFOLD,
                 f"LRCA / proposed time: {ours:.2f} (paper: {theirs:.2f}).")


def _claim_cbba_times_out(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    cbba = paper_figures.claim_solver("cbba")
    statement = (f"CBBA hits the time limit on the paper's instances (Table I: "
                 f"{_span(paper.loc[paper['solver'] == cbba, 'time_s_mean'])}, "
                 "\"fails to complete the task planning within 600 s\").")
    part = table[table["solver"] == cbba]
    if part.empty:
        return Claim(statement, None, f"`{cbba}` not in this run.")
    runs = int(part["trials"].sum())
    failed = int(part["timeouts"].sum())
    return Claim(statement, failed == runs,
                 f"{failed} of {runs} CBBA runs on {_count(len(part), 'instance')} hit the limit; mean time "
                 f"{_span(part['time_s_mean'])}.")


def _claim_same_routes(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("The memory-aware strategy does not change the solution: the proposed method and LRCA have "
                 "the same largest route on every instance (Table I; Section VI, \"without compromising "
                 "solution quality\").")
    absent = _missing(table, (_lrca(), _proposed()))
    if absent:
        return Claim(statement, None, absent)
    differ = []
    pairs = 0
    for instance, part in _instances(table):
        if {_lrca(), _proposed()} <= set(part.index):
            pairs += 1
            gap_km = part.loc[_proposed(), "dist_km_mean"] - part.loc[_lrca(), "dist_km_mean"]
            if abs(gap_km) > SAME_KM:
                differ.append(f"{instance}: {part.loc[_proposed(), 'dist_km_mean']:.3f} km against LRCA's "
                              f"{part.loc[_lrca(), 'dist_km_mean']:.3f} km")
    return Claim(statement, not differ, f"Equal on {pairs - len(differ)} of {pairs} instances"
                 + (f"; not on {_listed(differ)}." if differ else "."))


def _trend(ratios: dict[str, float], axis: int) -> tuple[float, str]:
    """Spearman correlation of the ratios with tasks (axis 0) or robots (axis 1), and the ratios in order."""
    ordered = sorted(ratios, key=lambda name: spec_size(name)[axis])
    values = pd.Series([ratios[name] for name in ordered])
    sizes = pd.Series([spec_size(name)[axis] for name in ordered])
    rho = float(values.corr(sizes, method="spearman")) if values.nunique() > 1 else 0.0
    return rho, ", ".join(f"{name} {ratios[name]:.2f}" for name in ordered)


def _claim_robot_trend(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = (f"With {FIXED_TASKS} tasks, as robots are added the proposed method approaches LRCA's solve "
                 "time while staying faster (Section V-B): the LRCA / proposed time ratio falls with the "
                 "number of robots and stays above 1.")
    ours = {k: v for k, v in _speedups(table).items() if spec_size(k)[0] == FIXED_TASKS}
    if len(ours) < MIN_SERIES:
        return Claim(statement, None, f"needs {MIN_SERIES} instances with {FIXED_TASKS} tasks, `{_lrca()}` "
                                      f"and `{_proposed()}`; this run has {len(ours)}.")
    rho, listed = _trend(ours, 1)
    paper_rho, _ = _trend({k: v for k, v in _speedups(paper).items() if k in ours}, 1)
    return Claim(statement, rho < 0 and min(ours.values()) > 1,
                 f"Ratios {listed}; rank correlation with robots {rho:+.2f} (paper, same instances: "
                 f"{paper_rho:+.2f}).")


def _claim_task_trend(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = (f"With {FIXED_ROBOTS} robots, the proposed method's advantage over LRCA grows with the number "
                 "of tasks (Section V-B): the LRCA / proposed time ratio rises with the tasks.")
    ours = {k: v for k, v in _speedups(table).items() if spec_size(k)[1] == FIXED_ROBOTS}
    if len(ours) < MIN_SERIES:
        return Claim(statement, None, f"needs {MIN_SERIES} instances with {FIXED_ROBOTS} robots, `{_lrca()}` "
                                      f"and `{_proposed()}`; this run has {len(ours)}.")
    rho, listed = _trend(ours, 0)
    paper_rho, _ = _trend({k: v for k, v in _speedups(paper).items() if k in ours}, 0)
    return Claim(statement, rho > 0,
                 f"Ratios {listed}; rank correlation with tasks {rho:+.2f} (paper, same instances: "
                 f"{paper_rho:+.2f}).")


def _claim_slow_baselines(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = (f"As the problem grows, OR-Tools and LKH3 take over {SLOW_S:g} s (Section V-B): on every "
                 f"instance where the paper's took over {SLOW_S:g} s, ours do too.")
    lines, checked, holds = [], 0, True
    slow_solvers = paper_figures.claim_solvers("slow")
    for solver in slow_solvers:
        slow = paper[(paper["solver"] == solver) & (paper["time_s_mean"] > SLOW_S)]["instance"]
        ours = table[(table["solver"] == solver) & table["instance"].isin(slow)]
        if ours.empty:
            continue
        checked += 1
        fast = ours[ours["time_s_mean"] <= SLOW_S]
        holds = holds and fast.empty
        lines.append(f"`{solver}`: {len(ours) - len(fast)} of {len(ours)} such instances over {SLOW_S:g} s "
                     f"(ours {_span(ours['time_s_mean'])})")
    if not checked:
        return Claim(statement, None, "no such instance with " + " or ".join(f"`{name}`" for name in slow_solvers)
                     + " in this run.")
    return Claim(statement, holds, "; ".join(lines) + ".")


def _ranking() -> tuple[str, ...]:
    """Section V-B's order by largest route: the proposed method (and LRCA), then Gurobi+LKH3, LKH3,
    OR-Tools and CBBA "in most cases" (``facts.toml``)."""
    return paper_figures.claim_solvers("ranking")


def _mean_ranks(table: pd.DataFrame, solvers: list[str]) -> pd.Series:
    """Mean rank (1 = least largest route, ties shared) of each of ``solvers`` over the instances that
    have all of them, in rank order; empty when no instance has them all."""
    part = table[table["solver"].isin(solvers)]
    complete = part.groupby(["group", "instance"])["solver"].transform("nunique") == len(solvers)
    part = part[complete]
    ranks = part.groupby(["group", "instance"])["dist_km_mean"].rank(method="average")
    return ranks.groupby(part["solver"]).mean().sort_values(kind="stable")


def _claim_ranking(table: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("By largest route the proposed method comes first, then Gurobi+LKH3, LKH3, OR-Tools and "
                 "CBBA, \"in most cases\" (Section V-B): read as the order of their mean ranks over the "
                 "instances, for those of them in this run.")
    solvers = [name for name in _ranking() if name in set(table["solver"])]
    ours = _mean_ranks(table, solvers) if _proposed() in solvers and len(solvers) >= MIN_SERIES else pd.Series()
    if ours.empty:
        return Claim(statement, None, f"needs `{_proposed()}` and {MIN_SERIES - 1} of "
                     + ", ".join(f"`{name}`" for name in _ranking()[1:]) + " on one instance.")
    theirs = _mean_ranks(paper[paper["instance"].isin(table["instance"])], solvers)

    def listed(ranks: pd.Series) -> str:
        return ", ".join(f"`{name}` {rank:.2f}" for name, rank in ranks.items())

    return Claim(statement, list(ours.index) == solvers,
                 f"Mean ranks: {listed(ours)} (paper, same instances: {listed(theirs)}).")


TABLE1_CLAIMS = (_claim_fastest, _claim_least_route, _claim_twofold, _claim_cbba_times_out, _claim_same_routes,
                 _claim_robot_trend, _claim_task_trend, _claim_slow_baselines, _claim_ranking)


def table1_claims(table: pd.DataFrame, paper: pd.DataFrame) -> list[Claim]:
    """The claims of Section V-B evaluated on our summary, restricted to the paper's instances.

    ``table`` has the columns of :data:`mrtpp.report.tables.COLUMNS`; ``paper`` is
    :func:`load_paper_table1`, used for the instance list, the proposed method's std and the paper's
    own figures quoted next to ours.
    """
    table = table[table["instance"].isin(paper["instance"])]
    return [check(table, paper) for check in TABLE1_CLAIMS]


def _ratio(value: float) -> str:
    """A ratio with two decimals near 1, two significant digits far from it."""
    if not np.isfinite(value):
        return "–"
    return f"{value:.2f}" if 0.1 <= value < 100 else f"{value:.2g}"


_ARROW = {1: " ▲", -1: " ▼", 0: ""}


def _beyond_std_lines(compared: pd.DataFrame) -> list[str]:
    """One list item per solver: how many instances lie beyond the paper's std in time and in largest route."""
    lines = []
    for solver, part in compared.groupby("solver", sort=False):
        twice = set(part["instance"][part["instance"].duplicated()])
        parts = []
        for column, paper_mean, ours, what, show in (
                ("time_beyond_std", "paper_time_s_mean", "time_s_mean", "time", _seconds_signed),
                ("dist_beyond_std", "paper_dist_km_mean", "dist_km_mean", "largest route", _km_signed)):
            off = part[part[column] != 0]
            above, below = int((off[column] > 0).sum()), int((off[column] < 0).sum())
            head = f"{what} on {len(off)} of {len(part)}"
            if off.empty:
                parts.append(head)
                continue
            head += f" ({above} above, {below} below)"
            listed = ", ".join(f"{_instance_label(r, twice)} ({show(getattr(r, ours) - getattr(r, paper_mean))})"
                               for r in off.itertuples())
            parts.append(f"{head}: {listed}")
        lines.append(f"- `{solver}`: " + "; ".join(parts) + ".")
    return lines


def _instance_label(row, twice: set[str]) -> str:
    """The instance's name, with the paper's group when Table I lists it in two (T200R50)."""
    return f"{row.instance} in {row.paper_group}" if row.instance in twice else row.instance


def _seconds_signed(value: float) -> str:
    return ("+" if value >= 0 else "−") + _seconds(abs(value))


def _km_signed(value: float) -> str:
    return f"{value:+.2f} km".replace("-", "−")


def table1_markdown(grid: str, table: pd.DataFrame, paper: pd.DataFrame) -> str:
    """The markdown of ``<grid>-vs-paper.md``: scope, claims, then one line per instance and solver."""
    compared = compare_table1(table, paper)
    ours_only = sorted(set(table["solver"]) - set(paper["solver"]))
    absent = [name for name in dict.fromkeys(paper["instance"]) if name not in set(table["instance"])]
    lines = [f"# `{grid}` against the paper's Table I (Section V-B)", "",
             f"Compared: the {_count(compared['instance'].nunique(), 'instance')} and "
             f"{_count(compared['solver'].nunique(), 'solver')} of this run that Table I reports "
             f"({', '.join(f'`{s}`' for s in dict.fromkeys(compared['solver']))}). "
             + (f"Not in the paper: {', '.join(f'`{s}`' for s in ours_only)}. " if ours_only else "")
             + (f"Table I instances not in this run: {', '.join(absent)}. " if absent else "")
             + "The paper's figures are means ± std over its 10 draws on its own map and machine (Intel "
               "Core i7-8700, Python); ratios are ours / paper. The claims compare our solvers with each "
               "other on our run, so they do not depend on the machine.", "", "## The paper's claims on this run",
             ""]
    lines += [claim.markdown() for claim in table1_claims(table, paper)]
    lines += ["", "## Beyond the paper's standard deviation", "",
              "Per solver, the instances where our mean differs from the paper's mean by more than the paper's "
              "std (the difference, ours minus the paper's, in brackets).", ""]
    lines += _beyond_std_lines(compared)
    lines += ["", "## Per instance and solver", "",
              "| Instance | Solver | Paper time [s] | Our time [s] | Time ratio | Paper largest route [km] "
              "| Our largest route [km] | Route ratio |", "|---|---|---|---|---|---|---|---|"]
    for r in compared.itertuples():
        label = r.instance if r.paper_group == r.group else f"{r.instance} (paper: {r.paper_group})"
        marks = (f" †{r.infeasible}" if r.infeasible else "") + (f" ⏱{r.failures}" if r.failures else "")
        lines.append(f"| {label} | {r.solver} | {r.paper_time_s_mean:.3g} ± {r.paper_time_s_std:.2g} | "
                     f"{r.time_s_mean:.3g} ± {r.time_s_std:.2g}{_ARROW[r.time_beyond_std]} | "
                     f"{_ratio(r.time_ratio)} | {r.paper_dist_km_mean:.2f} ± {r.paper_dist_km_std:.2f} | "
                     f"{r.dist_km_mean:.2f} ± {r.dist_km_std:.2f}{_ARROW[r.dist_beyond_std]}{marks} | "
                     f"{_ratio(r.dist_ratio)} |")
    lines += ["", "▲ / ▼: our mean above / below the paper's by more than the paper's std; †n: n of our runs "
                  "infeasible; ⏱n: n of our runs timed out or crashed (scored as the limit and the penalty "
                  "distance, the paper's rule).", ""]
    return "\n".join(lines)


def write_table1_vs_paper(table: pd.DataFrame, out_dir: str | Path, grid: str,
                          paper: pd.DataFrame | None = None) -> list[Path]:
    """Write ``<grid>-vs-paper.csv`` and ``.md`` under ``out_dir`` when ``table`` has any of Table I's instances.

    File names come from :func:`mrtpp.core.files.output_path` (the whole grid name, made safe).
    Returns the paths written, or an empty list for a grid without paper instances (nothing written).
    """
    paper = load_paper_table1() if paper is None else paper
    if table.empty or not table["instance"].isin(paper["instance"]).any():
        return []
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    csv_path, md_path = output_path(out_dir, grid, "-vs-paper.csv"), output_path(out_dir, grid, "-vs-paper.md")
    compare_table1(table, paper).to_csv(csv_path, index=False, float_format="%.6g")
    md_path.write_text(table1_markdown(grid, table, paper))
    return [csv_path, md_path]


# ----------------------------------------------------------------------------------------------------
# Fig. 3


def compare_fig3(paths: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    """Our Fig. 3 summary (:func:`mrtpp.experiments.paths.summarise_paths`) beside the paper's, per map and planner.

    Columns :data:`FIG3_VS_COLUMNS`; ratios are ours / paper; pairs the paper lacks are left out.
    """
    merged = paths.merge(paper, on=["env", "planner"], suffixes=("", "_paper"))
    return pd.DataFrame({
        "env": merged["env"], "planner": merged["planner"], "tests": merged["tests"],
        "paper_time_ms_mean": merged["time_ms_mean_paper"], "time_ms_mean": merged["time_ms_mean"],
        "time_ratio": merged["time_ms_mean"] / merged["time_ms_mean_paper"],
        "paper_length_m_mean": merged["length_m_mean_paper"], "length_m_mean": merged["length_m_mean"],
        "length_ratio": merged["length_m_mean"] / merged["length_m_mean_paper"],
        "failures": merged["failures"],
    }, columns=FIG3_VS_COLUMNS)


def _maps(paths: pd.DataFrame, planners: tuple[str, ...]) -> list[tuple[str, pd.DataFrame]]:
    """(env, its rows of ``planners`` indexed by planner) per map, in table order."""
    return [(env, part.set_index("planner").loc[lambda p: p.index.isin(planners)])
            for env, part in paths.groupby("env", sort=False)]


def _claim_ovs_fastest(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = "OVS is the fastest of the paper's planners on every map (Fig. 3(a))."
    checked, misses = 0, []
    for env, part in _maps(paths, paper_figures.fig3_planners()):
        if "ovs" not in part.index or len(part) < 2:
            continue
        checked += 1
        best = part["time_ms_mean"].idxmin()
        if best != "ovs":
            misses.append(f"{env}: `{best}` {part.loc[best, 'time_ms_mean']:.3g} ms against "
                          f"{part.loc['ovs', 'time_ms_mean']:.3g} ms")
    if not checked:
        return Claim(statement, None, "needs `ovs` and another of the paper's planners on one map.")
    return Claim(statement, not misses, f"Fastest on {checked - len(misses)} of {checked} maps"
                 + (f"; not on {_listed(misses)}." if misses else "."))


def _claim_ovs_under_10ms(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = "OVS plans in under 10 ms on average on every map (Section V-A)."
    ovs = paths[paths["planner"] == "ovs"]
    if ovs.empty:
        return Claim(statement, None, "`ovs` not in this run.")
    times = ", ".join(f"{r.env} {r.time_ms_mean:.3g} ms" for r in ovs.itertuples())
    return Claim(statement, bool((ovs["time_ms_mean"] < 10).all()), f"Mean times: {times}.")


def _speed_margins(paths: pd.DataFrame) -> dict[str, float]:
    """Per map: the next-fastest paper planner's mean time over OVS's."""
    margins = {}
    for env, part in _maps(paths, paper_figures.fig3_planners()):
        if "ovs" in part.index and len(part) > 1 and part.loc["ovs", "time_ms_mean"] > 0:
            margins[env] = part.drop(index="ovs")["time_ms_mean"].min() / part.loc["ovs", "time_ms_mean"]
    return margins


def _claim_ovs_margin(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    theirs = _speed_margins(paper)
    worst = min(theirs.values())
    statement = (f"OVS outperforms the other planners by {worst:.0f}x in the worst case (Section V-A: "
                 "\"up to 3x in the worst case and 7x in the best case\"): on every map the next-fastest "
                 f"planner takes at least {worst:.0f} times as long.")
    ours = _speed_margins(paths)
    if not ours:
        return Claim(statement, None, "needs `ovs` and another of the paper's planners on one map.")
    listed = ", ".join(f"{env} {value:.1f}x" for env, value in ours.items())
    paper_listed = ", ".join(f"{env} {value:.1f}x" for env, value in theirs.items())
    return Claim(statement, min(ours.values()) >= round(worst),
                 f"Next-fastest over OVS: {listed} (paper: {paper_listed}).")


def _claim_astar_grid(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = "A* has the shortest mean path of the grid planners (A*, JPS, Neural A*) on every map (Fig. 3(b))."
    checked, misses = 0, []
    for env, part in _maps(paths, GRID_PLANNERS):
        if "astar" not in part.index or len(part) < 2:
            continue
        checked += 1
        best = part["length_m_mean"].idxmin()
        if best != "astar":
            misses.append(f"{env}: `{best}` {part.loc[best, 'length_m_mean']:.2f} m against "
                          f"{part.loc['astar', 'length_m_mean']:.2f} m")
    if not checked:
        return Claim(statement, None, "needs `astar` and another grid planner on one map.")
    return Claim(statement, not misses, f"Shortest on {checked - len(misses)} of {checked} maps"
                 + (f"; not on {_listed(misses)}." if misses else "."))


def _claim_shortest_by_map(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("Of the paper's planners, A* has the shortest mean path on the small and medium maps and "
                 "OVS on the large one (Section V-A).")
    expected = {"small": "astar", "medium": "astar", "large": "ovs"}
    found, misses = [], []
    for env, part in _maps(paths, paper_figures.fig3_planners()):
        if env not in expected or expected[env] not in part.index:
            continue
        best = part["length_m_mean"].idxmin()
        found.append(f"{env} `{best}`")
        if best != expected[env]:
            misses.append(env)
    if not found:
        return Claim(statement, None, "needs the maps small, medium or large with `astar` or `ovs`.")
    return Claim(statement, not misses, f"Shortest: {', '.join(found)}.")


def _claim_neural_timeout(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    statement = ("Neural A* fails every query on the large map by the time limit (Section V-A, \"fails to "
                 "generate collision-free paths within the 1499.99 ms limit in all trials\").")
    row = paths[(paths["env"] == "large") & (paths["planner"] == "neural-astar")]
    if row.empty:
        return Claim(statement, None, "`neural-astar` on the map `large` not in this run.")
    r = row.iloc[0]
    return Claim(statement, int(r["failures"]) == int(r["tests"]),
                 f"{int(r['failures'])} of {int(r['tests'])} queries failed; mean time {r['time_ms_mean']:.4g} ms.")


def _length_margins(paths: pd.DataFrame) -> dict[str, float]:
    """Per map: OVS's mean length over the shortest mean of the other paper planners, minus 1, in percent."""
    margins = {}
    for env, part in _maps(paths, paper_figures.fig3_planners()):
        if "ovs" in part.index and len(part) > 1:
            best = part.drop(index="ovs")["length_m_mean"].min()
            margins[env] = 100.0 * (part.loc["ovs", "length_m_mean"] / best - 1.0)
    return margins


def _claim_ovs_close(paths: pd.DataFrame, paper: pd.DataFrame) -> Claim:
    tolerance_pct = max(_length_margins(paper).values())
    statement = ("OVS paths are close to the shortest (Section V-A, \"on par with that of A*\"): on every map "
                 f"OVS's mean length is within {tolerance_pct:.1f}% (the paper's own largest margin) of the "
                 "shortest mean of the other paper planners.")
    ours = _length_margins(paths)
    if not ours:
        return Claim(statement, None, "needs `ovs` and another of the paper's planners on one map.")
    listed = ", ".join(f"{env} {value:+.2f}%" for env, value in ours.items())
    optimum = paths[paths["planner"] == "ovs"]
    extra = ""
    if "over_optimum_pct_mean" in optimum and optimum["over_optimum_pct_mean"].notna().any():
        extra = "; over the optimum (`exact`), mean per query: " + ", ".join(
            f"{r.env} {r.over_optimum_pct_mean:+.2f}%" for r in optimum.itertuples())
    return Claim(statement, max(ours.values()) <= tolerance_pct,
                 f"OVS against the shortest other planner: {listed}{extra}.")


FIG3_CLAIMS = (_claim_ovs_fastest, _claim_ovs_under_10ms, _claim_ovs_margin, _claim_astar_grid,
               _claim_shortest_by_map, _claim_neural_timeout, _claim_ovs_close)


def fig3_claims(paths: pd.DataFrame, paper: pd.DataFrame) -> list[Claim]:
    """The claims of Section V-A evaluated on our Fig. 3 summary (columns of ``summarise_paths``).

    ``paper`` is :func:`load_paper_fig3`; the speed and length margins the claims use are the paper's own.
    """
    return [check(paths, paper) for check in FIG3_CLAIMS]


def fig3_markdown(paths: pd.DataFrame, paper: pd.DataFrame, maps: dict[str, str] | None = None) -> str:
    """The markdown of ``paths-vs-paper.md``; ``maps`` names the map each env ran on (``{env: spec}``)."""
    compared = compare_fig3(paths, paper)
    ours_only = sorted(set(paths["planner"]) - set(paper["planner"]))
    ran_on = ""
    if maps:
        ran_on = "Our maps: " + ", ".join(f"{env} `{spec}`" for env, spec in maps.items()) + ". "
    lines = ["# Path planners against the paper's Fig. 3 (Section V-A)", "",
             f"Compared: the maps and planners of this run that Fig. 3 reports. "
             + (f"Not in the paper: {', '.join(f'`{p}`' for p in ours_only)}. " if ours_only else "")
             + ran_on + "The paper's figures are means over its 1,000 queries per map on its own maps and "
               "machine; ratios are ours / paper (lengths compare only on the paper's own maps). The claims "
               "compare our planners with each other.", "", "## The paper's claims on this run", ""]
    lines += [claim.markdown() for claim in fig3_claims(paths, paper)]
    lines += ["", "## Per map and planner", "",
              "| Map | Planner | Paper time [ms] | Our time [ms] | Time ratio | Paper length [m] | Our length [m] "
              "| Length ratio | Our failures |", "|---|---|---|---|---|---|---|---|---|"]
    for r in compared.itertuples():
        lines.append(f"| {r.env} | {r.planner} | {r.paper_time_ms_mean:.4g} | {r.time_ms_mean:.4g} | "
                     f"{_ratio(r.time_ratio)} | {r.paper_length_m_mean:.2f} | {r.length_m_mean:.2f} | "
                     f"{_ratio(r.length_ratio)} | {r.failures} of {r.tests} |")
    return "\n".join(lines) + "\n"


def write_paths_vs_paper(paths: pd.DataFrame, results_dir: str | Path, maps: dict[str, str] | None = None,
                         paper: pd.DataFrame | None = None) -> list[Path]:
    """Write ``paths-vs-paper.csv`` and ``paths-vs-paper.md`` into ``results_dir``; return their paths.

    ``maps`` (``{env: map spec}``) is named in the markdown, since lengths only compare on the paper's maps.
    """
    paper = load_paper_fig3() if paper is None else paper
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    csv_path, md_path = results_dir / "paths-vs-paper.csv", results_dir / "paths-vs-paper.md"
    compare_fig3(paths, paper).to_csv(csv_path, index=False, float_format="%.6g")
    md_path.write_text(fig3_markdown(paths, paper, maps))
    return [csv_path, md_path]
