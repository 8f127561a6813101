"""Stopping rules shared by the task baselines (Table I protocol, Section V).

Two limits reach a baseline. ``time_limit`` is the failure limit of the benchmark (600 s in Table I): a
run past it is a failure. ``budget_s`` is the search budget of an anytime profile (the min-max
profiles): the search stops there and returns its best solution. A solver always plans to stop before
the failure limit, at a fixed fraction of it, so that building the model and reading back the result
still fit inside. Those fractions (:data:`~mrtpp.core.solver.USABLE_FRACTION`, :data:`~mrtpp.core.solver.KILL_FRACTION`)
belong to the solver contract, which ``auction-ls`` follows too.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

from mrtpp.core.solver import KILL_FRACTION, USABLE_FRACTION


@dataclass(frozen=True)
class Deadline:
    """When a search started and when it must stop (``time.perf_counter`` seconds).

    Attributes
    ----------
    start : the moment the solver began.
    stop_at : the moment the search must have ended.
    reason : what set ``stop_at``: ``"budget"`` (the anytime search budget) or ``"time limit"``
        (the usable share of the failure limit).
    kill_at : the moment a child process still running must be killed, just before the failure limit.
    """

    start: float
    stop_at: float
    reason: str
    kill_at: float

    @classmethod
    def begin(cls, time_limit_s: float, budget_s: float | None = None) -> "Deadline":
        """Start the clock now for a solver given the failure limit and an optional search budget."""
        if not time_limit_s > 0:
            raise ValueError(f"time limit must be positive, got {time_limit_s}")
        if budget_s is not None and not budget_s > 0:
            raise ValueError(f"search budget must be positive, got {budget_s}")
        usable_s = USABLE_FRACTION * time_limit_s
        budget = math.inf if budget_s is None else budget_s
        start = time.perf_counter()
        kill_at = start + KILL_FRACTION * time_limit_s
        if budget < usable_s:
            return cls(start, start + budget, "budget", kill_at)
        return cls(start, start + usable_s, "time limit", kill_at)

    def remaining_s(self) -> float:
        """Seconds left before ``stop_at`` (never negative)."""
        return max(0.0, self.stop_at - time.perf_counter())

    def kill_in_s(self) -> float:
        """Seconds left before ``kill_at`` (never negative)."""
        return max(0.0, self.kill_at - time.perf_counter())

    def elapsed_s(self) -> float:
        """Seconds since the solver began."""
        return time.perf_counter() - self.start

    def expired(self) -> bool:
        """True once ``stop_at`` has passed."""
        return time.perf_counter() >= self.stop_at
