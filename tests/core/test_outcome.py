"""Typed outcomes and the one stopping rule: the vocabulary, the record a solution carries, the rule's
arithmetic on an injected clock, and what a solver stopped by it reports."""

import math
import pickle

import pytest

from mrtpp.core.errors import InputError
from mrtpp.core.outcome import Outcome, StopReason
from mrtpp.core.problem import Solution, solution_document
from mrtpp.core.stopping import KILL_FRACTION, USABLE_FRACTION, StoppingRule
from small_instances import euclidean_problem


class ManualClock:
    """A seconds counter that moves only when told to (``advance``), or by ``step_s`` at every reading."""

    def __init__(self, now: float = 1000.0, step_s: float = 0.0) -> None:
        self.now, self.step_s = now, step_s

    def advance(self, seconds: float) -> None:
        self.now += seconds

    def __call__(self) -> float:
        self.now += self.step_s
        return self.now


def test_one_vocabulary_of_stop_reasons_stored_as_strings():
    assert {reason.value for reason in StopReason} == {
        "converged", "lower bound", "iterations", "search end", "budget", "time limit", "repeat"}
    assert StopReason("lower bound") is StopReason.LOWER_BOUND and f"{StopReason.REPEAT}" == "repeat"


def test_an_outcome_is_typed_and_kept_in_info_by_its_fields_that_differ_from_the_defaults():
    assert Outcome() == Outcome(None, True, None) and Outcome().as_info() == {}
    assert Outcome(StopReason.REPEAT, converged=False).as_info() == {"stopped_by": "repeat", "converged": False}
    note = "building the model took 3.0 s of the search time"
    assert Outcome(StopReason.BUDGET, budget_note=note).as_info() == {"stopped_by": "budget", "budget_note": note}
    with pytest.raises(TypeError, match="StopReason"):
        Outcome("budget")
    with pytest.raises(TypeError, match="converged"):
        Outcome(StopReason.BUDGET, converged="no")


def test_a_solution_records_its_outcome_beside_its_figures():
    problem = euclidean_problem(1, n_robots=2, n_tasks=4)
    solution = Solution([[0, 1], [2, 3]], {"rounds": 3}, Outcome(StopReason.ITERATIONS))
    assert Solution([[0, 1], [2, 3]]).outcome == Outcome()
    assert solution.recorded_info() == {"rounds": 3, "stopped_by": "iterations"}
    document = solution_document(problem, solution, solver="x", solve_time_s=0.1)
    assert document["info"] == {"rounds": 3, "stopped_by": "iterations"}


@pytest.mark.parametrize("limit, budget, item", [(0.0, None, "time limit"), (-1.0, None, "time limit"),
                                                 (True, None, "time limit"), ("600", None, "time limit"),
                                                 (600.0, 0.0, "budget_s"), (600.0, "1", "budget_s"),
                                                 (600.0, False, "budget_s"), (600.0, math.nan, "budget_s")])
def test_a_rule_takes_positive_seconds_only(limit, budget, item):
    with pytest.raises(InputError, match=f"{item}: expected a positive number of seconds"):
        StoppingRule(limit, budget)


def test_the_budget_sets_the_stop_when_it_comes_before_the_usable_share_of_the_limit():
    clock = ManualClock()
    deadline = StoppingRule(100.0, 10.0, clock).start()
    assert (deadline.reason, deadline.budget_s) == (StopReason.BUDGET, 10.0)
    assert deadline.start == 1000.0 and deadline.stop_at == 1010.0
    assert deadline.limit_at == pytest.approx(1000.0 + USABLE_FRACTION * 100.0)
    assert deadline.kill_at == pytest.approx(1000.0 + KILL_FRACTION * 100.0)
    clock.advance(4.0)
    assert deadline.elapsed_s() == 4.0 and deadline.remaining_s() == 6.0 and not deadline.expired()
    clock.advance(6.0)
    assert deadline.expired() and deadline.remaining_s() == 0.0 and not deadline.past_limit()
    clock.advance(100.0)
    assert deadline.past_limit() and deadline.kill_in_s() == 0.0


def test_the_usable_share_of_the_limit_sets_the_stop_otherwise():
    clock = ManualClock()
    short = StoppingRule(2.0, 10.0, clock).start()
    assert short.reason is StopReason.TIME_LIMIT and short.budget_s == 10.0
    assert short.stop_at - short.start == pytest.approx(1.8) and short.kill_at - short.start == pytest.approx(1.94)
    assert short.stop_at == short.limit_at
    unbudgeted = StoppingRule(2.0, clock=clock).start()
    assert unbudgeted.reason is StopReason.TIME_LIMIT and unbudgeted.budget_s is None
    assert StoppingRule(2.0, math.inf, clock).start().reason is StopReason.TIME_LIMIT
    endless = StoppingRule(clock=clock).start()
    assert endless.stop_at == endless.kill_at == math.inf and not endless.expired()


def test_a_solver_default_budget_applies_only_when_the_rule_gives_none():
    clock = ManualClock()
    assert StoppingRule(600.0, clock=clock).start(10.0).budget_s == 10.0
    assert StoppingRule(600.0, 1.0, clock).start(10.0).budget_s == 1.0
    assert StoppingRule(600.0, math.inf, clock).start(10.0).reason is StopReason.TIME_LIMIT  # none at all


def test_a_rule_crosses_to_the_solve_child_and_compares_without_its_clock():
    rule = StoppingRule(600.0, 10.0)
    assert pickle.loads(pickle.dumps(rule)) == rule == StoppingRule(600.0, 10.0, ManualClock())
    assert StoppingRule(600, 1).budget_s == 1.0 and isinstance(StoppingRule(600, 1).limit_s, float)


def test_a_solver_cut_short_by_its_deadline_reports_it_on_the_rule_clock():
    from mrtpp.baselines.tasks.cbba import CBBASolver

    problem = euclidean_problem(6, n_robots=4, n_tasks=20)
    stopped = CBBASolver().solve(problem, stop=StoppingRule(60.0, clock=ManualClock(step_s=100.0)), seed=0)
    assert stopped.outcome == Outcome(StopReason.TIME_LIMIT, converged=False) and stopped.info["rounds"] == 1
    budgeted = CBBASolver().solve(problem, stop=StoppingRule(60.0, 1.0, ManualClock(step_s=2.0)), seed=0)
    assert budgeted.outcome == Outcome(StopReason.BUDGET, converged=False)
    done = CBBASolver().solve(problem, stop=StoppingRule(60.0, clock=ManualClock()), seed=0)
    assert done.outcome == Outcome(StopReason.CONVERGED) and done.info["rounds"] > 1
