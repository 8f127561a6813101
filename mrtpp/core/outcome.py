"""How a solve ended, as types: why its search stopped and whether it stands by its routes.

Every task solver returns, with its routes, an :class:`Outcome`: the :class:`StopReason` its search
stopped for (``None`` for a method without a search to stop, such as the auction), whether it converged
in the benchmark's sense (``False``: it could not finish, and the run is scored as a timeout, the paper's
rule for a run that does not finish, Section V-B) and, when its set-up outlasted the search budget, a
one-line note saying which. Figures of one solver only (rounds, statuses of its backend) stay in the
solution's free-form ``info``. The harness reads these fields, never strings in ``info``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class StopReason(StrEnum):
    """Why a search stopped; the value is what the results store and the solution documents keep."""

    CONVERGED = "converged"
    """Nothing was left to change: every robot agrees on every winner (CBBA), or no move improves."""
    LOWER_BOUND = "lower bound"
    """The best largest route reached a lower bound on the optimum (the search bound of
    :mod:`mrtpp.core.bounds` within the solver's tolerance, or a MILP's dual bound): proven optimal."""
    ITERATIONS = "iterations"
    """The count its settings set ran out: rounds, generations, solves (CBBA's ``max_rounds`` too)."""
    SEARCH_END = "search end"
    """The underlying search ended by its own rule before any deadline (OR-Tools' solution limit or a
    local optimum)."""
    BUDGET = "budget"
    """The search budget ran out (:class:`mrtpp.core.stopping.StoppingRule`)."""
    TIME_LIMIT = "time limit"
    """The usable share of the failure limit ran out (:class:`mrtpp.core.stopping.StoppingRule`)."""
    REPEAT = "repeat"
    """Its state repeated: the rounds cycle and would never converge (CBBA)."""


@dataclass(frozen=True)
class Outcome:
    """How one solve ended.

    Attributes
    ----------
    stopped_by : why the search stopped; ``None`` for a method without a search to stop.
    converged : ``False`` when the solver stopped before it could converge and does not stand by its
        routes (its state repeated, or a deadline cut it short): the benchmark scores the run as a timeout
        and keeps its routes and time for inspection. A search stopped by its budget, its set count or its
        own rule answers its best and has converged in this sense.
    budget_note : one line saying which set-up outlasted the search budget (building a model, printing a
        problem), when one did; the benchmark's budget rule quotes it.
    """

    stopped_by: StopReason | None = None
    converged: bool = True
    budget_note: str | None = None

    def __post_init__(self) -> None:
        if self.stopped_by is not None and not isinstance(self.stopped_by, StopReason):
            raise TypeError(f"stopped_by: expected a StopReason or None, got {self.stopped_by!r}")
        if not isinstance(self.converged, bool):
            raise TypeError(f"converged: expected True or False, got {self.converged!r}")

    def as_info(self) -> dict:
        """The fields that differ from the defaults, under their names, as a stored row's and a solution
        document's ``info`` keeps them (``stopped_by`` as its string value)."""
        info: dict = {}
        if self.stopped_by is not None:
            info["stopped_by"] = self.stopped_by.value
        if not self.converged:
            info["converged"] = False
        if self.budget_note is not None:
            info["budget_note"] = self.budget_note
        return info
