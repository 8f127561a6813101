"""Run LKH-3 on TSPLIB problem files in a child process, so that a crash is an error, not a dead parent.

Two builds of LKH-3 can run here (the baselines LKH-3 and MILP + LKH-3 of Table I):

* an ``LKH`` executable on ``PATH``, driven through a parameter file and a ``TOUR_FILE``;
* otherwise the LKH-3.0.8 embedded in ``elkai``, through ``elkai._elkai.solve_problem``. That entry
  point reads in-memory problems only for plain TSP/ATSP (a ``DEMAND_SECTION`` read from ``:stdin:``
  crashes the process), so every problem is written to a real file in a temporary directory and named in
  ``PROBLEM_FILE``. It runs in a child Python process: a segmentation fault kills only the child, and
  the parent raises :class:`LKHError` naming the signal.

An :class:`LKHSession` keeps one such child for many calls: the child imports elkai once (about 27 ms
of interpreter start-up here), then solves the problems the parent sends it over a pipe, one JSON line
per call. An anytime search therefore pays the start-up once, in ``warm_up`` before its clock starts,
instead of once per LKH-3 run (14 runs in a 2 s budget lost 0.38 s to it). A child that crashed or
was killed at a time allowance is replaced by a fresh one; the crash or the timeout is still the
error of that call. :func:`solve` is the one-shot form: its own session, closed when it returns.

Tours come back as LKH prints them: 1-based node ids, depot copies of a multi-vehicle problem numbered
above ``DIMENSION``. LKH treats ``SEED = 0`` as "seed from the clock", so callers pass ``seed + 1``.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from mrtpp.core.kernels import typed

# The child keeps file descriptor 1 for its answers and points LKH's own prints at /dev/null. Each call
# runs in a fork of it: elkai keeps state between calls (a second ADCVRP in one process crashes it), and
# a fork starts every call from the state just after the import. The fork's id comes first, so that the
# parent can kill a call past its allowance and keep the child.
_SERVER = """
import json, os, sys
answers = os.fdopen(os.dup(1), "w")
os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
import elkai._elkai as lkh
answers.write("ready\\n"); answers.flush()
for line in sys.stdin:
    params, problem = json.loads(line)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        try:
            reply = {"tour": lkh.solve_problem(params, problem)}
        except Exception as error:
            reply = {"error": f"{type(error).__name__}: {error}"}
        with os.fdopen(write, "w") as out:
            out.write(json.dumps(reply))
        os._exit(0)
    os.close(write)
    answers.write(json.dumps({"pid": pid}) + "\\n"); answers.flush()
    with os.fdopen(read) as result:
        text = result.read()
    status = os.waitpid(pid, 0)[1]
    if not text:
        text = json.dumps({"signal": os.WTERMSIG(status)} if os.WIFSIGNALED(status) else {"exit": status})
    answers.write(text + "\\n"); answers.flush()
"""
_START_S = 30.0  # allowance for the child interpreter to import elkai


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
    lines.append(matrix_text(weights))
    for section, rows in (sections or {}).items():
        lines.append(section)
        lines += rows
    lines.append("EOF")
    return "\n".join(lines) + "\n"


_WRITE_ROWS_SIGNATURE = "int64(int64[:, :], uint8[:])"


@njit(cache=True)  # compiled for _WRITE_ROWS_SIGNATURE when first used
def _write_rows(weights, out):
    """Digits of the non-negative ``weights``, space-separated, one row a line, into ``out``; bytes used."""
    pos = 0
    for i in range(weights.shape[0]):
        for j in range(weights.shape[1]):
            if j > 0:
                out[pos] = 32
                pos += 1
            value = weights[i, j]
            first = pos
            while True:
                out[pos] = 48 + value % 10
                pos += 1
                value //= 10
                if value == 0:
                    break
            last = pos - 1
            while first < last:
                out[first], out[last] = out[last], out[first]
                first += 1
                last -= 1
        out[pos] = 10
        pos += 1
    return pos


def matrix_text(weights: np.ndarray) -> str:
    """The rows of a non-negative integer matrix as TSPLIB prints them (no trailing newline).

    A numba kernel (compiled when this module is imported): printing the 651 x 651 matrix of a T500R50
    transform with ``" ".join(map(str, row))`` took 0.6 s on this loaded machine, inside the solver's
    clock.
    """
    weights = np.ascontiguousarray(weights, dtype=np.int64)
    if weights.size and weights.min() < 0:
        raise ValueError("TSPLIB weights must be non-negative")
    width = len(str(int(weights.max()))) + 1 if weights.size else 1
    out = np.empty(weights.size * width + weights.shape[0], dtype=np.uint8)
    return out[:typed(_write_rows, _WRITE_ROWS_SIGNATURE)(weights, out) - 1].tobytes().decode()


def _parameter_text(params: dict[str, object]) -> str:
    return "".join(f"{key}\n" if value is True else f"{key} = {value}\n" for key, value in params.items())


def solve(jobs: list[LKHJob], *, timeout_s: float) -> list[list[int]]:
    """Run every job (in order, in one child process for elkai) and return their tours.

    Parameters
    ----------
    jobs : the problems to solve.
    timeout_s : wall-clock allowance for all jobs together, the child's start included; past it the
        child is killed.

    Raises
    ------
    LKHError : LKH-3 rejected a problem (the message names the job and LKH's complaint) or crashed
        (the message names the signal); :class:`LKHTimeout` when it ran out of time.
    """
    with LKHSession() as session:
        return session.solve(jobs, timeout_s=timeout_s)


def run_elkai(calls: list[tuple[str, str]], *, timeout_s: float, names: list[str] | None = None) -> list[list[int]]:
    """Call ``elkai._elkai.solve_problem(params, problem)`` for each pair, in a child process.

    This is the raw entry point under :func:`solve`; ``problem`` is the in-memory text LKH reads when
    the parameters say ``PROBLEM_FILE = :stdin:`` (empty otherwise).
    """
    with LKHSession() as session:
        return session.run_elkai(calls, timeout_s=timeout_s, names=names)


class LKHSession:
    """One child process that solves LKH-3 problems for as many calls as its owner makes.

    ``start()`` launches the child and waits until elkai is imported (call it before a timed solve);
    the calls start it themselves when needed. With an ``LKH`` executable on ``PATH`` each job runs the
    executable, as there is no interpreter to keep. ``close()`` (or leaving the ``with`` block) ends the
    child; so does the owner's exit, which closes the child's standard input.
    """

    def __init__(self) -> None:
        self._exe = lkh_executable()
        self._child: subprocess.Popen | None = None
        self._ready = False
        self._buffer = b""
        self._unread = 0
        self._folder = tempfile.TemporaryDirectory(prefix="mrtpp-lkh-")
        self._calls = 0

    def __enter__(self) -> "LKHSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self, timeout_s: float = _START_S) -> None:
        """Launch the elkai child if none is running and wait until it is ready to solve."""
        if self._exe is not None:
            return
        if self._child is None:
            self._launch()
        if not self._ready:
            stop_at = time.perf_counter() + timeout_s
            if self._read_line(stop_at) != b"ready":
                self._kill()
                raise LKHError("LKH-3 (elkai) child did not start")
            self._ready = True

    def close(self) -> None:
        """End the child and remove the problem files."""
        if self._child is not None and self._ready:
            self._child.stdin.close()
            try:
                self._child.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                pass
        self._kill()
        self._folder.cleanup()

    def solve(self, jobs: list[LKHJob], *, timeout_s: float) -> list[list[int]]:
        """Run every job in order and return their tours (see :func:`solve`)."""
        if not jobs:
            return []
        folder = Path(self._folder.name)
        self._calls += 1
        files = []
        for k, job in enumerate(jobs):
            path = folder / f"{self._calls}-{k}-{_file_safe(job.name)}.tsp"
            path.write_text(job.problem)
            files.append({"PROBLEM_FILE": path})
            if job.initial_tour is not None:
                start = folder / f"{self._calls}-{k}-initial.tour"
                start.write_text(_tour_text(job.initial_tour))
                files[-1]["INITIAL_TOUR_FILE"] = start
        try:
            if self._exe is None:
                calls = [(_parameter_text({**named, **job.params}), "") for job, named in zip(jobs, files)]
                return self.run_elkai(calls, timeout_s=timeout_s, names=[job.name for job in jobs])
            return _run_executable(self._exe, jobs, files, folder, timeout_s)
        finally:
            for path in folder.glob(f"{self._calls}-*"):
                path.unlink()

    def run_elkai(self, calls: list[tuple[str, str]], *, timeout_s: float,
                  names: list[str] | None = None) -> list[list[int]]:
        """Send each ``(params, problem)`` pair to the child in turn (see :func:`run_elkai`)."""
        names = names or [f"job {k}" for k in range(len(calls))]
        stop_at = time.perf_counter() + timeout_s
        tours = []
        for name, call in zip(names, calls):
            started = None
            try:
                if self._child is not None:
                    self._drain()
                self.start(timeout_s=max(stop_at - time.perf_counter(), 0.0))
                self._child.stdin.write(json.dumps(call).encode() + b"\n")
                self._child.stdin.flush()
                started = self._read_line(stop_at)
                line = None if started is None else self._read_line(stop_at)
            except LKHTimeout:
                self._stop_call(started)
                raise LKHTimeout(f"LKH-3 (elkai) ran past its {timeout_s:.1f} s allowance on {', '.join(names)}") \
                    from None
            except (BrokenPipeError, LKHError):
                line = None
            if line is None:
                raise self._died(name)
            reply = json.loads(line)
            if "signal" in reply:
                raise LKHError(f"LKH-3 (elkai) crashed with {_signal_name(reply['signal'])} while solving {name}")
            if "tour" not in reply:
                raise LKHError(f"LKH-3 (elkai) failed: {name}: {reply.get('error') or 'exit status ' + str(reply['exit'])}")
            tours.append(reply["tour"])
        return tours

    def _stop_call(self, started: bytes | None) -> None:
        """Kill the call in progress (its fork, or the whole child if it never said which fork it is)."""
        try:
            pid = json.loads(started)["pid"] if started else None
        except (ValueError, KeyError, TypeError):
            pid = None
        if pid is None:
            self._kill()
            return
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self._unread += 1  # its answer is read before the next call, not on the caller's clock

    def _launch(self) -> None:
        self._child = subprocess.Popen([sys.executable, "-c", _SERVER], stdin=subprocess.PIPE,
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self._ready = False
        self._buffer = b""
        self._unread = 0

    def _drain(self) -> None:
        """Read the answers of calls killed earlier; a child that does not give them is replaced."""
        try:
            while self._unread:
                if self._read_line(time.perf_counter() + 5.0) is None:
                    raise LKHTimeout("no answer")
                self._unread -= 1
        except LKHTimeout:
            self._kill()

    def _read_line(self, stop_at: float) -> bytes | None:
        """The child's next answer line; ``None`` at end of file; :class:`LKHTimeout` past ``stop_at``."""
        out = self._child.stdout.fileno()
        while b"\n" not in self._buffer:
            wait_s = stop_at - time.perf_counter()
            if wait_s <= 0 or not select.select([out], [], [], wait_s)[0]:
                raise LKHTimeout("no answer in time")
            chunk = os.read(out, 1 << 16)
            if not chunk:
                return None
            self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        return line

    def _died(self, name: str) -> LKHError:
        """The error for a child that stopped answering while solving ``name``; a new child replaces it."""
        child = self._child
        try:
            code = child.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self._kill()
            code = child.returncode
        errors = child.stderr.read().decode(errors="replace").strip()
        self._kill()
        if code is not None and code < 0:
            return LKHError(f"LKH-3 (elkai) crashed with {_signal_name(-code)} while solving {name}")
        message = errors.splitlines()[-1] if errors else f"exit code {code}"
        return LKHError(f"LKH-3 (elkai) failed: {name}: {message}")

    def _kill(self) -> None:
        if self._child is not None:
            self._child.kill()
            self._child.wait()
            for pipe in (self._child.stdin, self._child.stdout, self._child.stderr):
                pipe.close()
            self._child = None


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
