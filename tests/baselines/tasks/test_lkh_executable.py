"""The `LKH` executable path of the LKH-3 adapters, driven through a stand-in executable on PATH.

No LKH-3 binary is packaged for this machine, so the stand-in is a small script named ``LKH`` that does
what the real executable does with a parameter file (read ``PROBLEM_FILE`` and the other parameters,
solve, write ``TOUR_FILE``), solving with the very LKH-3 build embedded in elkai. The adapters' own code
for that path (parameter and problem files, process handling, tour-file parsing) runs for real.
"""

import os
import stat
import sys

import pytest

from mrtpp.baselines.tasks.lkh3 import LKH3MinMaxSolver, LKH3Solver
from mrtpp.baselines.tasks.lkh_runner import lkh_backend
from mrtpp.baselines.tasks.milp_lkh3 import MILPLKH3Solver
from mrtpp.core.problem import load_problem, validate
from mrtpp.core.stopping import StoppingRule

STAND_IN = """#!{python}
import sys
import elkai._elkai as lkh

params, tour_file = [], None
for line in open(sys.argv[1]):
    key, _, value = line.partition("=")
    if key.strip() == "TOUR_FILE":
        tour_file = value.strip()
    else:
        params.append(line)
tour = lkh.solve_problem("".join(params), "")
with open(tour_file, "w") as out:
    out.write("TYPE : TOUR\\nDIMENSION : %d\\nTOUR_SECTION\\n" % len(tour))
    out.write("\\n".join(map(str, tour)) + "\\n-1\\nEOF\\n")
"""


@pytest.fixture
def lkh_on_path(tmp_path, monkeypatch):
    exe = tmp_path / "LKH"
    exe.write_text(STAND_IN.format(python=sys.executable))
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    return exe


@pytest.mark.parametrize("solver, budget_s", [(lambda: LKH3Solver(max_trials=100), None),
                                              (LKH3MinMaxSolver, 2.0), (MILPLKH3Solver, None)])
def test_adapters_run_an_lkh_executable_on_path_and_say_so(solver, budget_s, lkh_on_path, test_data):
    assert lkh_backend() == f"LKH executable at {lkh_on_path}"
    problem = load_problem(test_data / "auction/T30R5-s2-exact.json")
    solution = solver().solve(problem, stop=StoppingRule(60.0, budget_s), seed=0)
    assert solution.info["lkh"] == f"LKH executable at {lkh_on_path}"
    assert [v for v in validate(problem, solution) if "over max_distance" not in v] == []
