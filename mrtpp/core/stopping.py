"""The one stopping rule every task solver is given: the failure limit and the search budget.

Two limits reach a solver (Table I protocol, Section V). The failure limit ``limit_s`` (600 s in Table I)
is the benchmark's: a run past it is a failure. The search budget ``budget_s`` is how long an anytime
search may search (the min-max profiles; the grid's ``budget_s``, ``mrtpp plan --budget``): it stops there
and answers its best. A solver without a budget of its own given (``budget_s = None``) uses its own
default, if it has one. Every solver plans to stop at :data:`USABLE_FRACTION` of the failure limit at the
latest, so that building a model and reading back its result still fit inside, and a child process it
runs (LKH-3) is killed at :data:`KILL_FRACTION` of it.

A :class:`StoppingRule` is what the caller gives; ``solve`` starts its clock with
:meth:`StoppingRule.start`, at its first line, and asks the :class:`Deadline` it gets what is left and
which of the budget or the limit set the stop.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from numbers import Real
from typing import Callable

from mrtpp.core.errors import InputError, shown
from mrtpp.core.outcome import StopReason

USABLE_FRACTION = 0.9
"""Share of the failure limit a search may use; the rest is left for set-up and read-back."""

KILL_FRACTION = 0.97
"""Share of the failure limit after which a child process (LKH-3) is killed."""


def _seconds(value, item: str) -> float:
    """``value`` as a positive number of seconds (``inf`` allowed), else :class:`InputError` naming ``item``."""
    if isinstance(value, bool) or not isinstance(value, Real) or not value > 0:
        raise InputError(f"{item}: expected a positive number of seconds, got {shown(value)}")
    return float(value)


@dataclass(frozen=True)
class Deadline:
    """A started clock: when the solve began and when its search must stop (seconds of ``clock``).

    Attributes
    ----------
    start : the moment the solve began.
    stop_at : the moment the search must have ended.
    reason : what set ``stop_at``: :attr:`StopReason.BUDGET` (the search budget) or
        :attr:`StopReason.TIME_LIMIT` (the usable share of the failure limit).
    limit_at : the moment the usable share of the failure limit ends (``stop_at`` unless the budget comes
        first), for a solver whose budget bounds one phase only.
    kill_at : the moment a child process still running must be killed, just before the failure limit.
    budget_s : the search budget in force, the solver's own default when none was given (``None``: none).
    clock : the seconds counter all of them are read on.
    """

    start: float
    stop_at: float
    reason: StopReason
    limit_at: float
    kill_at: float
    budget_s: float | None
    clock: Callable[[], float] = field(default=time.perf_counter, compare=False, repr=False)

    def remaining_s(self) -> float:
        """Seconds left before ``stop_at`` (never negative)."""
        return max(0.0, self.stop_at - self.clock())

    def kill_in_s(self) -> float:
        """Seconds left before ``kill_at`` (never negative)."""
        return max(0.0, self.kill_at - self.clock())

    def elapsed_s(self) -> float:
        """Seconds since the solve began."""
        return self.clock() - self.start

    def expired(self) -> bool:
        """True once ``stop_at`` has passed."""
        return self.clock() >= self.stop_at

    def past_limit(self) -> bool:
        """True once ``limit_at`` has passed, whatever the budget."""
        return self.clock() >= self.limit_at


@dataclass(frozen=True)
class StoppingRule:
    """The failure limit and the search budget of one solve (module docstring).

    Attributes
    ----------
    limit_s : the failure limit in seconds (``inf``: none).
    budget_s : the search budget in seconds (``inf``: none, however a solver defaults); ``None`` leaves
        the solver's own default.
    clock : the seconds counter the deadlines are read on (``time.perf_counter``; a test gives its own).
        A compiled search that reads ``time.perf_counter`` itself is given ``Deadline.stop_at`` on it.

    Raises
    ------
    InputError
        A limit or budget that is not a positive number of seconds.
    """

    limit_s: float = math.inf
    budget_s: float | None = None
    clock: Callable[[], float] = field(default=time.perf_counter, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "limit_s", _seconds(self.limit_s, "time limit"))
        if self.budget_s is not None:
            object.__setattr__(self, "budget_s", _seconds(self.budget_s, "budget_s"))

    def start(self, default_budget_s: float | None = None) -> Deadline:
        """Start the clock now, for a solver whose own budget is ``default_budget_s`` (``None``: none).

        The search stops at the budget (this rule's, else the default) when it comes before the usable
        share of the limit, else at that share.
        """
        budget_s = default_budget_s if self.budget_s is None else self.budget_s
        usable_s = USABLE_FRACTION * self.limit_s
        start = self.clock()
        limit_at, kill_at = start + usable_s, start + KILL_FRACTION * self.limit_s
        if budget_s is not None and budget_s < usable_s:
            return Deadline(start, start + budget_s, StopReason.BUDGET, limit_at, kill_at, budget_s, self.clock)
        return Deadline(start, limit_at, StopReason.TIME_LIMIT, limit_at, kill_at, budget_s, self.clock)
