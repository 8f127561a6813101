"""The task-solver contract shared by the proposed auction (Section IV-B) and every task baseline.

A task solver is a class built as ``Solver(**settings)``; ``solve(problem, *, stop, seed)`` returns routes
and how the solve ended (:class:`TaskSolver`). ``stop`` is the one
:class:`~mrtpp.core.stopping.StoppingRule` of the solve: the failure limit and the search budget.
Everything else a solver may offer is *declared*, never probed:

- ``anytime`` (default ``False``): an anytime search, which spends the rule's search budget; a grid
  gives its budget, always below the failure limit;
- ``compat_modes`` (default ``()``): the modes its ``compat`` setting accepts (``mrtpp plan --compat``);
- ``warm_up()`` (default: nothing to do): compiles kernels or starts helper processes, before any clock;
- ``roles`` (default ``()``): the fixed parts it takes in the experiments that pick solvers by role
  (:data:`ROLES`; :func:`solvers_with_role` lists the registered solvers of one).

Every built-in solver subclasses :class:`TaskSolverBase`, which holds those defaults and the one settings
mechanism (a frozen dataclass built from a named profile plus keyword overrides, :func:`settings_for`). A
plug-in (``MRTPP_SOLVERS``) need not subclass it: :func:`declared` is the one place that reads a declared
feature of any solver class or instance and applies the default when a plug-in leaves it out.

The helpers every solver may share live here too, not in any one method: :func:`check_compat`,
:func:`warm_up_problem` and :data:`OVER_LIMIT_FACTOR`.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar, Mapping, Protocol, TypeVar

import numpy as np

from mrtpp.core import registry
from mrtpp.core.errors import InputError
from mrtpp.core.problem import Problem, Solution
from mrtpp.core.stopping import StoppingRule

BUDGET_TOLERANCE = 0.02
"""An anytime solve may answer up to this share past its search budget ``budget_s`` (the 2% budget rule), and
never less than :data:`BUDGET_SLACK_MIN_S`; a later answer is scored a timeout
(:func:`mrtpp.experiments.grid.make_row`), with the solver's ``outcome.budget_note`` (one line: what took the
time, e.g. building its model) when it gives one."""

BUDGET_SLACK_MIN_S = 0.1
"""The least overrun the budget rule allows, in seconds: on a loaded machine OR-Tools alone overruns its own
time limit by up to 80 ms, and process scheduling adds to it."""


def over_budget(solve_time_s: float, budget_s: float | None) -> bool:
    """Whether a solve that took ``solve_time_s`` broke the budget rule for ``budget_s`` (``None``: no budget)."""
    return budget_s is not None and solve_time_s > budget_s + max(BUDGET_TOLERANCE * budget_s, BUDGET_SLACK_MIN_S)


COMPAT_MODES = ("default", "reference")
"""The values of a ``compat`` setting: the method done right, or the released code's behaviour."""

OVER_LIMIT_FACTOR = 0.1
"""Algorithm 2, line 13: a bid whose route, back to the depot, would exceed ``D_max`` is multiplied by this
(the auction, LRCA and CBBA's over-limit rule)."""


class TaskSolver(Protocol):
    """A method that assigns and orders tasks for every robot.

    Solvers are constructed as ``Solver(**settings)``, where ``settings`` holds every option that
    changes the output. ``solve`` returns routes only; distances and feasibility are always recomputed
    by :func:`mrtpp.core.problem.evaluate`. ``stop`` gives the failure limit and the search budget (a
    solve starts its clock with ``stop.start()``); ``seed`` fixes any randomness. The solution's
    ``outcome`` (:class:`~mrtpp.core.outcome.Outcome`) says why the search stopped, and
    ``converged=False`` that it stopped without converging. The optional features (module docstring)
    are read with :func:`declared`.
    """

    name: str

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution: ...


def check_compat(solver: str, compat: str) -> str:
    """``compat`` if it is a known mode (:data:`COMPAT_MODES`), else :class:`InputError` naming the solver."""
    if compat not in COMPAT_MODES:
        raise InputError(f"{solver}: compat '{compat}': expected one of {', '.join(COMPAT_MODES)}")
    return compat


def warm_up_problem() -> Problem:
    """Two robots and three tasks: a tiny problem on which a ``warm_up`` runs every kernel once.

    Its matrices are C-contiguous read-only float64 like every problem's, so a kernel compiled (or loaded
    from the cache) on it is the one a timed solve calls.
    """
    robots = np.array([[0.0, 0.0], [10.0, 0.0]])
    tasks = np.array([[0.0, 5.0], [10.0, 5.0], [5.0, 10.0]])
    C_rt = np.hypot(*(robots[:, None, :] - tasks[None, :, :]).transpose(2, 0, 1))
    C_t = np.hypot(*(tasks[:, None, :] - tasks[None, :, :]).transpose(2, 0, 1))
    return Problem.from_matrices("warm-up", robots, tasks, C_rt, C_t, C_rt.T, max_tasks=2)


Settings = TypeVar("Settings")


def settings_for(solver: str, profiles: Mapping[str, Settings], profile: str,
                 overrides: Mapping[str, Any]) -> Settings:
    """The settings of ``solver``: the frozen dataclass ``profiles[profile]`` with ``overrides`` replaced.

    Raises
    ------
    InputError
        ``profile`` is not one of ``profiles``, or an override is not a field of its dataclass (one line
        naming the solver and the known names).
    """
    try:
        base = profiles[profile]
    except KeyError:
        raise InputError(f"{solver}: unknown profile '{profile}' (known: {', '.join(profiles)})") from None
    known = [item.name for item in dataclasses.fields(base)]
    unknown = [key for key in overrides if key not in known]
    if unknown:
        raise InputError(f"{solver}: unknown setting '{unknown[0]}' (known: {', '.join(known) or 'none'})")
    return dataclasses.replace(base, **overrides)


@dataclasses.dataclass(frozen=True)
class NoSettings:
    """The settings of a solver without options."""


@dataclasses.dataclass(frozen=True)
class CompatSettings:
    """The settings of a solver whose one option is its mode (``auction``, ``lrca``).

    Attributes
    ----------
    compat : ``"default"`` (the method done right) or ``"reference"`` (the released code's routes).
    """

    compat: str = "default"


ROLES: dict[str, str] = {
    "improver": "a strong anytime search worth a long budget: `mrtpp best-known improve` runs it by default",
    "inflation-probe": "a fast solve whose timing `mrtpp perf --inflation` measures alone and beside a busy search",
    "busy-neighbour": "the busy search `mrtpp perf --inflation` runs beside the measured solves",
    "matrix-comparison": "the scaling study also solves on the exact matrices, to compare plans on the true lengths",
}
"""Every role a solver may declare (``roles``), and what taking it means."""


class TaskSolverBase:
    """What every built-in task solver subclasses: the declared features' defaults and the settings.

    A subclass sets ``name``, its settings dataclass's ``profiles`` (name to frozen instance) and the
    ``profile`` it starts from, and declares ``anytime`` or ``compat_modes`` when they apply; an anytime
    search with a budget of its own, for a rule that gives none, sets ``default_budget_s``. Built as
    ``Solver(**settings)``, it holds ``settings`` (the profile with the given settings replaced, see
    :func:`settings_for`) and ``params`` (them as a dict, which adapters record in ``info``). A ``compat``
    setting is checked against :data:`COMPAT_MODES`.
    """

    name: ClassVar[str] = ""
    anytime: ClassVar[bool] = False
    default_budget_s: ClassVar[float | None] = None
    compat_modes: ClassVar[tuple[str, ...]] = ()
    roles: ClassVar[tuple[str, ...]] = ()
    profiles: ClassVar[Mapping[str, Any]] = {"default": NoSettings()}
    profile: ClassVar[str] = "default"

    def __init__(self, **settings: Any) -> None:
        self.settings = settings_for(self.name, self.profiles, self.profile, settings)
        self.params = dataclasses.asdict(self.settings)
        if "compat" in self.params:
            check_compat(self.name, self.params["compat"])

    def warm_up(self) -> None:
        """Nothing to prepare (the default): compile kernels or start helper processes in an override."""

    def solve(self, problem: Problem, *, stop: StoppingRule, seed: int) -> Solution:
        """Assign and order every task; routes only (see :class:`TaskSolver`)."""
        raise NotImplementedError(f"{type(self).__name__}.solve")


def _nothing_to_warm_up() -> None:
    """The ``warm_up`` of a solver that declares none."""


_DEFAULTS: dict[str, Any] = {"anytime": TaskSolverBase.anytime, "compat_modes": TaskSolverBase.compat_modes,
                             "warm_up": _nothing_to_warm_up, "roles": TaskSolverBase.roles}


def declared(solver: Any, feature: str) -> Any:
    """The optional ``feature`` a solver class or instance declares, or the contract's default.

    ``feature`` is ``"anytime"`` (a bool), ``"compat_modes"`` or ``"roles"`` (tuples) or ``"warm_up"`` (a
    callable, bound when ``solver`` is an instance: call ``declared(instance, "warm_up")()``). This is the one
    place a default is applied, for plug-ins that do not subclass :class:`TaskSolverBase`.
    """
    try:
        default = _DEFAULTS[feature]
    except KeyError:
        raise ValueError(f"'{feature}' is not an optional feature of the solver contract "
                         f"(known: {', '.join(_DEFAULTS)})") from None
    return getattr(solver, feature, default)


def solvers_with_role(role: str) -> tuple[str, ...]:
    """The names of the registered solvers whose class declares ``role`` (:data:`ROLES`), in the registry's order.

    Raises
    ------
    ValueError
        ``role`` is not one of :data:`ROLES`.
    InputError
        A registered solver cannot be loaded.
    """
    if role not in ROLES:
        raise ValueError(f"'{role}' is not a solver role (known: {', '.join(ROLES)})")
    return tuple(name for name in registry.solvers.names() if role in declared(registry.task_solver(name), "roles"))
