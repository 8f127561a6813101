"""A fresh-interpreter solver child (``python -m mrtpp.harness.child``) for hosts that cannot fork one.

Reads a pickled ``(problem, solver, settings, stop, seed, task_solvers)`` job (``stop`` the run's
:class:`~mrtpp.core.stopping.StoppingRule`) from standard input and writes the pickled outcome of
:func:`mrtpp.harness.isolation.solve_once` to standard output.
"""

import pickle
import sys

from mrtpp.core import registry
from mrtpp.harness.isolation import solve_once


def main() -> None:
    problem, solver, settings, stop, seed, task_solvers = pickle.loads(sys.stdin.buffer.read())
    registry.TASK_SOLVERS.update(task_solvers)
    sys.stdout.buffer.write(pickle.dumps(solve_once(problem, solver, settings, stop, seed)))


if __name__ == "__main__":
    main()
