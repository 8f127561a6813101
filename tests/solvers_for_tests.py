"""Test-only task solvers that misbehave on purpose: they exercise the harness's isolation."""

import os
import signal
import time

from mrtpp.core.problem import Solution


def _round_robin(problem) -> Solution:
    routes = [[] for _ in range(problem.n_robots)]
    for task in range(problem.n_tasks):
        routes[task % problem.n_robots].append(task)
    return Solution(routes)


class SleepySolver:
    """Valid round-robin routes after a short nap (long enough to be caught mid-grid)."""

    name = "sleepy"

    def solve(self, problem, *, stop, seed):
        time.sleep(0.4)
        return _round_robin(problem)


class SlowSolver:
    """Never finishes on its own."""

    name = "slow"

    def solve(self, problem, *, stop, seed):
        while True:
            time.sleep(1.0)


class SegfaultSolver:
    """Dies as a crashing native library would."""

    name = "segfault"

    def solve(self, problem, *, stop, seed):
        os.kill(os.getpid(), signal.SIGSEGV)


class RaisingSolver:
    """Raises an ordinary exception."""

    name = "raising"

    def solve(self, problem, *, stop, seed):
        raise RuntimeError("deliberate failure")


class ForgetfulSolver:
    """Returns routes that leave a task out: an invalid solution."""

    name = "forgetful"

    def solve(self, problem, *, stop, seed):
        routes = _round_robin(problem).routes
        routes[0] = routes[0][1:]
        return Solution(routes)


class ColdCacheSolver:
    """Its first warm-up on a machine is slow (a numba compile writing its disk cache); later ones are quick."""

    name = "cold-cache"

    def __init__(self, cache_file: str) -> None:
        self.cache_file = cache_file

    def warm_up(self):
        if not os.path.exists(self.cache_file):
            time.sleep(2.0)
            open(self.cache_file, "w").close()

    def solve(self, problem, *, stop, seed):
        return _round_robin(problem)


class RestlessSolver:
    """Fast, but each call on the same problem returns other routes (a solver that is not deterministic)."""

    name = "restless"

    def __init__(self) -> None:
        self.calls = 0

    def solve(self, problem, *, stop, seed):
        self.calls += 1
        routes = _round_robin(problem).routes
        return Solution(routes[self.calls % len(routes):] + routes[:self.calls % len(routes)])


class NappingSolver:
    """Writes its process id to the file ``MRTPP_TEST_PID_FILE`` names, then sleeps far past any test."""

    name = "napping"

    def solve(self, problem, *, stop, seed):
        with open(os.environ["MRTPP_TEST_PID_FILE"], "w") as out:
            out.write(str(os.getpid()))
        time.sleep(600.0)
        return _round_robin(problem)


class PlainSolver:
    """A plug-in that declares nothing beyond ``name`` and ``solve`` (no base class, no ``warm_up``)."""

    name = "plain"

    def solve(self, problem, *, stop, seed):
        return _round_robin(problem)


class BudgetedSolver:
    """A plug-in anytime search without the base class: it declares ``anytime`` itself and records the
    search budget its stopping rule gives."""

    name = "budgeted"
    anytime = True

    def solve(self, problem, *, stop, seed):
        return Solution(_round_robin(problem).routes, {"budget_s": stop.start().budget_s})


class PlainPlanner:
    """A plug-in path planner without the base class: OVS's ``plan`` alone (no batch form, no statistics)."""

    name = "plain-ovs"

    def __init__(self, pmap, robot_radius_m: float = 2.5) -> None:
        from mrtpp.methods.ovs import OVSPlanner

        self._ovs = OVSPlanner(pmap, robot_radius_m)
        self.params = {"robot_radius_m": float(robot_radius_m), "plain": True}

    def plan(self, start, goal):
        return self._ovs.plan(start, goal)
