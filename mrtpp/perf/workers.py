"""Time the perf workloads of one or two source trees in one run, the repetitions interleaved.

Each tree gets a worker process (:mod:`mrtpp.perf.worker`) started with the same interpreter and
environment, its tree first on ``PYTHONPATH``. Only one worker computes at a time. For every metric
both prepare (untimed), then repetition ``k`` times the trees in turn, the order reversed every other
repetition (A B, B A, ...), so a drift of the machine's speed falls on both alike.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from mrtpp.core.errors import InputError
from mrtpp.perf.worker import WORKLOADS_FILE_ENV

WORKER_SCRIPT = Path(__file__).with_name("worker.py")
_STDERR_TAIL_CHARS = 2000


class WorkerError(RuntimeError):
    """A worker died or a workload raised: the message names the tree and the workload."""


class Worker:
    """One tree's worker process; ``call`` sends a request and returns its answer."""

    def __init__(self, label: str, root: Path, workloads_file: Path | None = None):
        self.label, self.root = label, Path(root).resolve()
        self._stderr = tempfile.TemporaryFile(mode="w+")
        path = [str(self.root)] + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
        env.pop(WORKLOADS_FILE_ENV, None)
        if workloads_file is not None:
            env[WORKLOADS_FILE_ENV] = str(Path(workloads_file).resolve())
        self._process = subprocess.Popen([sys.executable, "-P", str(WORKER_SCRIPT)], cwd=self.root, env=env,
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                         text=True, bufsize=1)
        ready = self._read("start")
        package = Path(ready["package"]).resolve()
        if package.parent != self.root:
            self.close()
            raise WorkerError(f"{label}: imported mrtpp from {package}, not from {self.root}")
        self.metrics = {item["name"]: item for item in ready["metrics"]}

    def _read(self, what: str) -> dict:
        line = self._process.stdout.readline()
        if not line:
            self._process.wait()
            raise WorkerError(f"{self.label} ({self.root}): worker ended during {what} "
                              f"(exit {self._process.returncode}):\n{self._stderr_tail()}")
        answer = json.loads(line)
        if "error" in answer:
            raise WorkerError(f"{self.label} ({self.root}): {what} failed:\n{answer['error']}")
        return answer

    def _stderr_tail(self) -> str:
        self._stderr.seek(0)
        return self._stderr.read()[-_STDERR_TAIL_CHARS:]

    def call(self, command: str, name: str) -> dict:
        """Send ``{"cmd": command, "name": name}`` and return the answer."""
        self._process.stdin.write(json.dumps({"cmd": command, "name": name}) + "\n")
        self._process.stdin.flush()
        return self._read(f"{command} {name}")

    def close(self) -> None:
        """Ask the worker to exit and wait for it."""
        if self._process.poll() is None:
            try:
                self._process.stdin.write(json.dumps({"cmd": "exit"}) + "\n")
                self._process.stdin.close()
            except OSError:
                pass
            try:
                self._process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self._process.kill()
        self._stderr.close()


@dataclass
class Samples:
    """The timings of one metric: seconds per operation, per tree, in repetition order."""

    name: str
    unit: str
    checked: bool
    seconds: dict[str, list[float]] = field(default_factory=dict)
    quality: dict[str, dict] = field(default_factory=dict)


@dataclass
class Measurement:
    """:class:`Samples` by metric name in measuring order, and the metric names each tree offers."""

    samples: dict[str, Samples]
    offered: dict[str, list[str]]


def measure(trees: dict[str, Path], quick: bool, only: set[str] | None = None,
            progress: Callable[[str], None] | None = None, workloads_file: Path | None = None) -> Measurement:
    """Time every workload of the first tree (and of the others where they have it), interleaved.

    ``trees`` maps a label to a source tree; the first is the one under test, whose workloads set the
    metrics and repetition counts; a metric only another tree has is not timed (but listed in
    :attr:`Measurement.offered`). ``workloads_file``: every tree runs that file's workloads instead of
    its own (:mod:`mrtpp.perf.large`).

    Raises
    ------
    WorkerError
        When a worker cannot start or a workload fails (naming the tree and the workload).
    """
    say = progress or (lambda text: None)
    workers: list[Worker] = []
    try:
        for label, root in trees.items():
            say(f"starting {label}")
            workers.append(Worker(label, root, workloads_file))
        results = {}
        for name, spec in workers[0].metrics.items():
            if only is not None and name not in only:
                continue
            sides = [worker for worker in workers if name in worker.metrics]
            samples = Samples(name, spec["unit"], spec["checked"], {worker.label: [] for worker in sides})
            for worker in sides:
                say(f"{name}: preparing {worker.label}")
                worker.call("prepare", name)
            repetitions = spec["quick_reps"] if quick else spec["full_reps"]
            for rep in range(repetitions):
                say(f"{name}: repetition {rep + 1} of {repetitions}")
                for worker in (sides if rep % 2 == 0 else sides[::-1]):
                    seconds = worker.call("run", name)["seconds"]
                    samples.seconds[worker.label].append(seconds / worker.metrics[name]["per"])
            for worker in sides:
                samples.quality[worker.label] = worker.call("quality", name)["quality"]
            results[name] = samples
        return Measurement(results, {worker.label: list(worker.metrics) for worker in workers})
    finally:
        for worker in workers:
            worker.close()


def check_trees(trees: dict[str, Path]) -> None:
    """Fail with one line when a tree has no perf workloads (``mrtpp/perf/workloads.py``, formerly
    ``mrtpp/perf_workloads.py``)."""
    for label, root in trees.items():
        package = Path(root) / "mrtpp"
        if not ((package / "perf" / "workloads.py").is_file() or (package / "perf_workloads.py").is_file()):
            raise InputError(f"{label} ({root}) has no mrtpp/perf/workloads.py: no perf workloads to measure")
