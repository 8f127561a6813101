"""End to end against the released implementation: the paper's map and example instance, our OVS matrices
(return legs as the released code takes them), our auction and LRCA in reference mode -> the released routes."""

import json

import pytest

from mrtpp.baselines.tasks.lrca import LRCASolver
from mrtpp.methods.auction import AuctionSolver
from mrtpp.sources.costs import build_cost_matrices
from mrtpp.maps import load_map
from mrtpp.core.problem import Problem
from mrtpp.core.stopping import StoppingRule
from mrtpp.sources.scenario import load_instance


@pytest.mark.parametrize("solver, key", [(AuctionSolver, "lmta"), (LRCASolver, "lrca")])
def test_paper_example_from_map_to_routes(solver, key, shared_dir):
    pmap = load_map(shared_dir / "data/paper-large-map.json")
    instance = load_instance(shared_dir / "data/paper-example-T100R10.json")
    m = build_cost_matrices(pmap, instance, "ovs", return_legs="reversed", workers=1, cache_dir=None)
    problem = Problem.from_matrices(instance.name, instance.robots, instance.tasks, m.C_rt, m.C_t, m.C_tr)
    expected = json.loads((shared_dir / "fixtures/auction/paper-example-T100R10-ovs.json").read_text())
    routes = solver(compat="reference").solve(problem, stop=StoppingRule(60.0), seed=0).routes
    assert routes == expected["expected"]["reference"][key]["routes"]
