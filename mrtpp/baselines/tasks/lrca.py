"""LRCA, the lazy-based review consensus algorithm of [8]: the baseline of the memory-aware auction.

The same consensus loop as :mod:`mrtpp.methods.auction` (lazy bid refresh, crossover review, allocation),
with the bid that auction-based planners compute without the memory-aware strategy (Section IV-B):
the marginal gain ``f(p + [j]) - f(p)`` of equation (1), ``f(p) = sum_k lambda ** (d_k / unit)`` with
``d_k`` the distance from the depot to the k-th task, both sums rebuilt along the whole route for every
bid, O(|route|) per bid. Mathematically it equals the memory-aware bid, so both planners give the same
routes except where floating-point ties fall differently.

The loop's bookkeeping is shared as well (in a round only the robots whose choice was assigned bid
again, from candidate lists sorted once per robot), so the two planners compute the same bids and
differ only in what one costs. On the perf instance T5000R500 (4.07 million bids; CPU-time medians on
a shared 2-core machine) LRCA takes 677 ms, against 1279 ms for a loop that visits every robot
every round and the auction's 335 ms; fitted growth from T200R20 to T5000R500 T^2.12 -> T^1.90.

In default mode it applies the same ``D_max`` rule as the auction (x0.1 when the task plus the way
back exceeds ``D_max``); in ``compat="reference"`` mode, like the released code, it has no distance
limit at all and works in kilometres rounded to 5 decimals (docs/reference-mode.md, 'LRCA').
"""

from __future__ import annotations

from numba import njit

from mrtpp.methods.auction import run_auction
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.solver import COMPAT_MODES, OVER_LIMIT_FACTOR, CompatSettings, TaskSolverBase, warm_up_problem
from mrtpp.core.stopping import StoppingRule


@njit(cache=True)  # compiled for BID_SIGNATURE when first run (run_auction)
def route_marginal_gain(robot, task, route, n_route, route_length, C_rt, C_t, C_tr, max_distance, discount, unit):
    """``f(route + [task]) - f(route)``, both rewards summed from the depot, then the ``D_max`` rule.

    ``route_length`` is ignored: every distance is rebuilt along the route.
    """
    reward = 0.0
    if n_route > 0:
        distance = C_rt[robot, route[0]]
        reward += discount ** (distance / unit)
        for k in range(n_route - 1):
            distance += C_t[route[k], route[k + 1]]
            reward += discount ** (distance / unit)
    extended = 0.0
    distance = C_rt[robot, route[0] if n_route > 0 else task]
    extended += discount ** (distance / unit)
    for k in range(n_route):
        distance += C_t[route[k], route[k + 1] if k + 1 < n_route else task]
        extended += discount ** (distance / unit)
    gain = extended - reward
    if distance + C_tr[task, robot] > max_distance:
        gain *= OVER_LIMIT_FACTOR
    return gain


@njit(cache=True)  # compiled for BID_SIGNATURE when first run (run_auction)
def reference_route_marginal_gain(robot, task, route, n_route, route_length, C_rt, C_t, C_tr, max_distance,
                                  discount, unit):
    """The released LRCA bid: the same marginal gain on lengths in units, with no distance limit."""
    reward = 0.0
    if n_route > 0:
        distance = C_rt[robot, route[0]]
        reward += discount ** distance
        for k in range(n_route - 1):
            distance += C_t[route[k], route[k + 1]]
            reward += discount ** distance
    extended = 0.0
    distance = C_rt[robot, route[0] if n_route > 0 else task]
    extended += discount ** distance
    for k in range(n_route):
        distance += C_t[route[k], route[k + 1] if k + 1 < n_route else task]
        extended += discount ** distance
    return extended - reward


class LRCASolver(TaskSolverBase):
    """LRCA [8] on the shared consensus loop, bidding the full-route marginal gain.

    Parameters
    ----------
    compat : ``"default"`` or ``"reference"`` (the released LRCA's routes).
    """

    name = "lrca"
    compat_modes = COMPAT_MODES
    roles = ("inflation-probe",)
    profiles = {"default": CompatSettings()}

    def __init__(self, compat: str = "default", **settings) -> None:
        super().__init__(compat=compat, **settings)  # any other setting is an unknown one
        self.compat = self.settings.compat

    def solve(self, problem: Problem, *, stop: StoppingRule = StoppingRule(), seed: int = 0) -> Solution:
        """Assign and order every task; deterministic, ``stop`` and ``seed`` are unused."""
        return run_auction(problem, route_marginal_gain, reference_route_marginal_gain, self.compat)

    def warm_up(self) -> None:
        """Load or compile the kernels of this mode."""
        self.solve(warm_up_problem())
