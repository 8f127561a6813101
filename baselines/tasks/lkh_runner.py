"""Run LKH-3 on TSPLIB problem files in a child process, so that a crash is an error, not a dead parent.

Two builds of LKH-3 can run here (the baselines LKH-3 and MILP + LKH-3 of Table I):

* an ``LKH`` executable on ``PATH``, driven through a parameter file and a ``TOUR_FILE``;
* otherwise the LKH-3.0.8 embedded in ``elkai``, through ``elkai._elkai.solve_problem``. That entry
  point reads in-memory problems only for plain TSP/ATSP (a ``DEMAND_SECTION`` read from ``:stdin:``
  crashes the process), so every problem is written to a real file in a temporary directory and named in
  ``PROBLEM_FILE``. It runs in a fresh ``python -c`` child: a segmentation fault kills only the child,
  and the parent raises :class:`LKHError` naming the signal.

Tours come back as LKH prints them: 1-based node ids, depot copies of a multi-vehicle problem numbered
above ``DIMENSION``. LKH treats ``SEED = 0`` as "seed from the clock", so callers pass ``seed + 1``.
"""

from __future__ import annotations

import importlib.metadata
import json
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

_CHILD = """
import json, sys
import elkai._elkai as lkh
calls = json.load(open(sys.argv[1]))
for k, (params, problem, out) in enumerate(calls):
    try:
        tour = lkh.solve_problem(params, problem)
    except Exception as error:
        sys.stderr.write(f"job {k}: {type(error).__name__}: {error}\\n")
        sys.exit(3)
    with open(out, "w") as handle:
        json.dump(tour, handle)
"""


class LKHError(RuntimeError):
    """LKH-3 failed: it rejected a problem, crashed, or ran past its time allowance."""


class LKHTimeout(LKHError):
    """LKH-3 ran past its time allowance and was killed."""


@dataclass(frozen=True)
class LKHJob:
    """One LKH-3 run: a problem in TSPLIB text and its parameters (``PROBLEM_FILE`` is added here).

    Attributes
    ----------
    name : used in file names and error messages.
    problem : the TSPLIB problem text.
    params : LKH-3 parameters, written as ``KEY = value`` (``True`` writes a bare ``KEY``).
    initial_tour : a tour LKH returned for this problem's graph, to start from (``INITIAL_TOUR_FILE``).
    """

    name: str
    problem: str
    params: dict[str, object] = field(default_factory=dict)
    initial_tour: tuple[int, ...] | None = None


def lkh_executable() -> str | None:
    """Path of an ``LKH`` executable on ``PATH``, or ``None``."""
    return shutil.which("LKH")


def lkh_backend() -> str:
    """Which LKH-3 :func:`solve` runs, as recorded in a solution's ``info["lkh"]``."""
    exe = lkh_executable()
    if exe is not None:
        return f"LKH executable at {exe}"
    return f"elkai {importlib.metadata.version('elkai')} (embedded LKH-3.0.8)"


def tsplib_problem(
    name: str,
    problem_type: str,
    weights: np.ndarray,
    header: dict[str, object] | None = None,
    sections: dict[str, list[str]] | None = None,
) -> str:
    """TSPLIB text of an explicit full-matrix problem.

    Parameters
    ----------
    name, problem_type : ``NAME`` and ``TYPE`` (``ATSP``, ``ADCVRP``, ...).
    weights : (n, n) non-negative integer arc costs.
    header : extra specification lines, e.g. ``{"CAPACITY": 15}``.
    sections : extra data sections after the weights, e.g. ``{"DEMAND_SECTION": ["1 0", ...]}``.
    """
    weights = np.asarray(weights)
    lines = [f"NAME : {name}", f"TYPE : {problem_type}", f"DIMENSION : {len(weights)}",
             "EDGE_WEIGHT_TYPE : EXPLICIT", "EDGE_WEIGHT_FORMAT : FULL_MATRIX"]
    lines += [f"{key} : {value}" for key, value in (header or {}).items()]
    lines.append("EDGE_WEIGHT_SECTION")
    lines += [" ".join(map(str, row)) for row in weights.astype(np.int64).tolist()]
    for section, rows in (sections or {}).items():
        lines.append(section)
        lines += rows
    lines.append("EOF")
    return "\n".join(lines) + "\n"


def _parameter_text(params: dict[str, object]) -> str:
    return "".join(f"{key}\n" if value is True else f"{key} = {value}\n" for key, value in params.items())


def solve(jobs: list[LKHJob], *, timeout_s: float) -> list[list[int]]:
    """Run every job (in order, in one child process for elkai) and return their tours.

    Parameters
    ----------
    jobs : the problems to solve.
    timeout_s : wall-clock allowance for all jobs together; past it the child is killed.

    Raises
    ------
    LKHError : LKH-3 rejected a problem (the message names the job and LKH's complaint) or crashed
        (the message names the signal); :class:`LKHTimeout` when it ran out of time.
    """
    if not jobs:
        return []
    exe = lkh_executable()
    with tempfile.TemporaryDirectory(prefix="mrtpp-lkh-") as tmp:
        folder = Path(tmp)
        files = []
        for k, job in enumerate(jobs):
            path = folder / f"{k}-{_file_safe(job.name)}.tsp"
            path.write_text(job.problem)
            files.append({"PROBLEM_FILE": path})
            if job.initial_tour is not None:
                start = folder / f"{k}-initial.tour"
                start.write_text(_tour_text(job.initial_tour))
                files[-1]["INITIAL_TOUR_FILE"] = start
        if exe is None:
            calls = [(_parameter_text({**named, **job.params}), "") for job, named in zip(jobs, files)]
            return run_elkai(calls, timeout_s=timeout_s, names=[job.name for job in jobs])
        return _run_executable(exe, jobs, files, folder, timeout_s)


def run_elkai(calls: list[tuple[str, str]], *, timeout_s: float, names: list[str] | None = None) -> list[list[int]]:
    """Call ``elkai._elkai.solve_problem(params, problem)`` for each pair, in a child process.

    This is the raw entry point under :func:`solve`; ``problem`` is the in-memory text LKH reads when
    the parameters say ``PROBLEM_FILE = :stdin:`` (empty otherwise).
    """
    names = names or [f"job {k}" for k in range(len(calls))]
    with tempfile.TemporaryDirectory(prefix="mrtpp-elkai-") as tmp:
        folder = Path(tmp)
        outs = [folder / f"tour-{k}.json" for k in range(len(calls))]
        spec = folder / "calls.json"
        spec.write_text(json.dumps([[p, q, str(o)] for (p, q), o in zip(calls, outs)]))
        try:
            done = subprocess.run([sys.executable, "-c", _CHILD, str(spec)], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, text=True, timeout=max(timeout_s, 0.1))
        except subprocess.TimeoutExpired:
            raise LKHTimeout(f"LKH-3 (elkai) ran past its {timeout_s:.1f} s allowance on {', '.join(names)}") from None
        if done.returncode < 0:
            failed = next(name for name, out in zip(names, outs) if not out.exists())
            raise LKHError(f"LKH-3 (elkai) crashed with {_signal_name(-done.returncode)} while solving {failed}")
        if done.returncode != 0:
            message = done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit code {done.returncode}"
            if message.startswith("job "):
                index, _, rest = message[4:].partition(": ")
                if index.isdigit() and int(index) < len(names):
                    message = f"{names[int(index)]}: {rest}"
            raise LKHError(f"LKH-3 (elkai) failed: {message}")
        return [json.loads(out.read_text()) for out in outs]


def _run_executable(exe: str, jobs: list[LKHJob], files: list[dict[str, Path]], folder: Path,
                    timeout_s: float) -> list[list[int]]:
    stop_at = time.perf_counter() + timeout_s
    tours = []
    for k, (job, named) in enumerate(zip(jobs, files)):
        tour_file = folder / f"{k}.tour"
        par = folder / f"{k}.par"
        par.write_text(_parameter_text({**named, "TOUR_FILE": tour_file, **job.params}))
        try:
            done = subprocess.run([exe, str(par)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  timeout=max(stop_at - time.perf_counter(), 0.1))
        except subprocess.TimeoutExpired:
            raise LKHTimeout(f"LKH-3 ({exe}) ran past its {timeout_s:.1f} s allowance on {job.name}") from None
        if done.returncode < 0:
            raise LKHError(f"LKH-3 ({exe}) crashed with {_signal_name(-done.returncode)} while solving {job.name}")
        if done.returncode != 0 or not tour_file.exists():
            tail = " ".join(done.stdout.strip().splitlines()[-2:]) or f"exit code {done.returncode}"
            raise LKHError(f"LKH-3 ({exe}) failed on {job.name}: {tail}")
        tours.append(_read_tour_file(tour_file))
    return tours


def _tour_text(tour: tuple[int, ...]) -> str:
    return f"TYPE : TOUR\nDIMENSION : {len(tour)}\nTOUR_SECTION\n" + "\n".join(map(str, tour)) + "\n-1\nEOF\n"


def _read_tour_file(path: Path) -> list[int]:
    ids = []
    inside = False
    for token in path.read_text().split():
        if token == "TOUR_SECTION":
            inside = True
        elif inside:
            if token in ("-1", "EOF"):
                break
            ids.append(int(token))
    return ids


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _file_safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)[:40]
