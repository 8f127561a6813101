"""The solver and planner contracts: declared features, their defaults for plug-ins, one settings mechanism."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from mrtpp.core import registry
from mrtpp.experiments.anytime import load_anytime, solver_entries
from mrtpp.harness.config import SolverEntry, load_config, read_scenario
from mrtpp.harness.isolation import solve_once
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError
from mrtpp.maps import load_map
from mrtpp.planning import base as planner_contract
from mrtpp.planning.base import PathPlannerBase
from mrtpp.sources.scenario import draw_instance
from mrtpp.core.solver import (CompatSettings, TaskSolverBase, check_compat, declared, settings_for,
                          warm_up_problem)
from mrtpp.core.stopping import StoppingRule
from solvers_for_tests import BudgetedSolver, PlainPlanner, PlainSolver

from repo_paths import REPO
BUILT_IN_SOLVERS = sorted(name for name, target in registry.TASK_SOLVERS.items()
                          if target.startswith(("mrtpp.", "mrtpp.baselines.")))
BUILT_IN_PLANNERS = sorted(name for name, target in registry.PATH_PLANNERS.items()
                           if target.startswith(("mrtpp.", "mrtpp.baselines.")))


@pytest.mark.parametrize("name", BUILT_IN_SOLVERS)
def test_every_built_in_solver_subclasses_the_contract_and_declares_its_features(name):
    cls = registry.task_solver(name)
    assert issubclass(cls, TaskSolverBase) and cls.name == name
    assert isinstance(declared(cls, "anytime"), bool)
    # a compat mode is declared exactly when the constructor takes one (what `mrtpp plan --compat` needs)
    assert bool(declared(cls, "compat_modes")) == ("compat" in inspect.signature(cls).parameters)
    # the search budget comes with the stopping rule, never as a setting
    assert "budget_s" not in cls.profiles[cls.profile].__dataclass_fields__
    assert list(inspect.signature(cls.solve).parameters)[:2] == ["self", "problem"]
    assert {"stop", "seed"} <= set(inspect.signature(cls.solve).parameters)


@pytest.mark.parametrize("name", BUILT_IN_PLANNERS)
def test_every_built_in_planner_subclasses_the_contract_and_declares_its_time_limit(name):
    cls = registry.path_planner(name)
    assert issubclass(cls, PathPlannerBase) and cls.name == name
    assert planner_contract.declared(cls, "time_limited") == ("time_limit_ms" in inspect.signature(cls).parameters)


def test_a_plug_in_that_does_not_subclass_gets_the_defaults():
    assert declared(PlainSolver, "anytime") is False and declared(PlainSolver, "compat_modes") == ()
    assert declared(PlainSolver(), "warm_up")() is None
    assert declared(BudgetedSolver, "anytime") is True
    planner = PlainPlanner(load_map("small"), 0.25)
    for feature in ("last_expansions", "last_encoder_ms", "plan_lengths", "length_matrix", "node_legs"):
        assert planner_contract.declared(planner, feature) is None, feature
    assert planner_contract.declared(PlainPlanner, "time_limited") is False
    with pytest.raises(ValueError, match="not an optional feature"):
        declared(PlainSolver, "anytme")
    with pytest.raises(ValueError, match="not an optional feature"):
        planner_contract.declared(planner, "expansions")


def test_a_plug_in_solver_runs_through_the_harness(monkeypatch):
    monkeypatch.setitem(registry.TASK_SOLVERS, "plain", "tests.solvers_for_tests:PlainSolver")
    monkeypatch.setitem(registry.TASK_SOLVERS, "budgeted", "tests.solvers_for_tests:BudgetedSolver")
    config = load_config("smoke")
    assert config.solver_settings(SolverEntry("plain", "plain")) == {}
    assert config.solver_settings(SolverEntry("budgeted", "budgeted")) == {"budget_s": config.budget_s}
    settings, stop = config.solve_terms({"budget_s": 0.5})  # the stored budget goes to the rule
    assert settings == {} and (stop.limit_s, stop.budget_s) == (config.time_limit_s, 0.5)
    outcome = solve_once(warm_up_problem(), "budgeted", settings, stop, 0)
    assert (outcome.status, outcome.error, outcome.info["budget_s"]) == ("returned", None, 0.5)
    assert sorted(sum(outcome.routes, [])) == [0, 1, 2]
    assert solve_once(warm_up_problem(), "plain", {}, StoppingRule(10.0), 0).status == "returned"


def test_a_plug_in_planner_builds_matrices_pair_by_pair(monkeypatch):
    monkeypatch.setitem(registry.PATH_PLANNERS, "plain-ovs", "tests.solvers_for_tests:PlainPlanner")
    pmap = load_map("large")
    instance = draw_instance(pmap, "T6R2", seed=4)
    plain = build_cost_matrices(pmap, instance, "plain-ovs", workers=1, cache_dir=None)
    ovs = build_cost_matrices(pmap, instance, "ovs", workers=1, cache_dir=None)
    for name in ("C_rt", "C_t", "C_tr"):
        np.testing.assert_allclose(getattr(plain, name), getattr(ovs, name), rtol=0, atol=1e-9)


def test_plan_checks_compat_and_budget_against_what_the_solver_declares():
    from mrtpp.harness.plan import plan_settings

    settings, stop = plan_settings(registry.task_solver("lrca"), "lrca", "reference", None, 600.0)
    assert settings == {"compat": "reference"} and stop == StoppingRule(600.0)
    with pytest.raises(InputError, match="solver 'plain' has no --compat mode"):
        plan_settings(PlainSolver, "plain", "reference", None, 600.0)
    with pytest.raises(InputError, match="'sideways': expected 'reference' or 'default'"):
        plan_settings(registry.task_solver("lrca"), "lrca", "sideways", None, 600.0)
    assert plan_settings(BudgetedSolver, "budgeted", None, 5.0, 600.0) == ({}, StoppingRule(600.0, 5.0))
    with pytest.raises(InputError, match="solver 'plain' is not an anytime search"):
        plan_settings(PlainSolver, "plain", None, 5.0, 600.0)
    with pytest.raises(InputError, match="must be positive and below --time-limit 10"):
        plan_settings(BudgetedSolver, "budgeted", None, 10.0, 10.0)


def test_settings_come_from_a_named_profile_and_unknown_ones_are_input_errors():
    from mrtpp.baselines.tasks.cbba import CBBASettings
    from mrtpp.baselines.tasks.lkh3 import LKH3Solver

    profiles = {"paper": CBBASettings(), "warped": CBBASettings(bid_warping=True)}
    assert settings_for("cbba", profiles, "warped", {"max_rounds": 3}) == CBBASettings(bid_warping=True, max_rounds=3)
    with pytest.raises(InputError, match=r"cbba: unknown profile 'fast' \(known: paper, warped\)"):
        settings_for("cbba", profiles, "fast", {})
    with pytest.raises(InputError, match=r"lkh3: unknown setting 'max_trails' \(known: distance_factor, max_trials"):
        LKH3Solver(max_trails=3)
    auction = registry.task_solver("auction")
    assert auction().settings == CompatSettings() and auction(compat="reference").params == {"compat": "reference"}
    with pytest.raises(InputError, match="auction: unknown setting 'budget_s'"):
        auction(budget_s=1.0)
    with pytest.raises(InputError, match="lrca: compat 'released'"):
        registry.task_solver("lrca")(compat="released")
    assert check_compat("x", "reference") == "reference"


def scenario_entries() -> list[tuple[str, str, dict, StoppingRule]]:
    """Every solver column of the packaged scenario files, with the settings and the rule the grid gives it."""
    entries = []
    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        _, data = read_scenario(path)
        if "solvers" in data:
            config = load_config(path)
            entries += [(path.stem, e.name, *config.solve_terms(config.solver_settings(e))) for e in config.solvers]
        elif "anytime" in data:
            grid = load_anytime(path).sources[0].grid
            entries += [(path.stem, e.name, *grid.solve_terms(dict(e.settings)))
                        for e, _, _ in solver_entries(load_anytime(path))]
    return entries


@pytest.mark.parametrize("scenario, name, settings, stop", scenario_entries())
def test_every_solver_accepts_the_settings_the_scenario_files_give_it(scenario, name, settings, stop):
    solver = registry.task_solver(name)(**settings)
    assert solver.name == name
    assert stop.budget_s is None or declared(solver, "anytime")  # a budget only for a search that spends one


def test_there_is_one_warm_up_problem():
    sources = [p for top in ("mrtpp",) for p in (REPO / top).rglob("*.py")]
    defining = sorted(str(p.relative_to(REPO)) for p in sources if '"warm-up"' in p.read_text())
    assert defining == ["mrtpp/core/solver.py"]
    problem = warm_up_problem()
    assert (problem.n_robots, problem.n_tasks) == (2, 3)
    assert all(m.flags.c_contiguous and not m.flags.writeable for m in (problem.C_rt, problem.C_t, problem.C_tr))
