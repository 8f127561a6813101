"""Provenance of a measurement: the machine it ran on and the versions of what shapes its results."""

from __future__ import annotations

import os
import platform
from importlib import metadata

_PACKAGES = ("mrtpp", "numpy", "numba", "scipy", "shapely", "ortools", "elkai", "highspy", "gurobipy")


def versions() -> dict:
    """Installed versions of the packages that shape results and timings."""
    found = {}
    for name in _PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    found["python"] = platform.python_version()
    return found


def machine() -> dict:
    """The machine a run happened on."""
    return {"node": platform.node(), "system": platform.system(), "machine": platform.machine(),
            "processor": _cpu_model(), "cpus": os.cpu_count()}


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()
