"""One side of ``mrtpp perf``: the perf workloads of one source tree, timed on request.

Run as a script (``python -P perf_worker.py``) with the tree under test first on ``PYTHONPATH``, so that
``mrtpp`` and ``mrtpp.baselines`` are imported from that tree and nothing else: the working tree, or a revision
extracted from git (:mod:`mrtpp.perf.revisions`). The script itself uses only the standard library and
the tree's ``workloads()`` (``mrtpp.perf.workloads``, or ``mrtpp.perf_workloads`` in revisions before the
perf package), so one driver can time revisions older than itself; with ``$MRTPP_PERF_WORKLOADS_FILE``
set, the ``workloads()`` of that file instead (the driver's :mod:`mrtpp.perf.large`), on the tree's code.

Protocol: one JSON object per line on stdin, one answer per line on the original stdout (anything the
workloads print goes to stderr). First the worker sends ``{"ready": ..., "package": ..., "metrics": [...]}``;
then it answers ``{"cmd": "prepare", "name": N}`` (prepare and warm up, untimed), ``{"cmd": "run", "name": N}``
(``{"seconds": s}`` for one timed sample), ``{"cmd": "quality", "name": N}`` (the workload's quality
figures) and ``{"cmd": "exit"}``. An exception becomes ``{"error": "..."}`` and the worker goes on.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import time
import traceback


WORKLOADS_FILE_ENV = "MRTPP_PERF_WORKLOADS_FILE"
"""When set, the path of a workloads file to load instead of the tree's own (it imports the tree's ``mrtpp``)."""


def _isolate() -> None:
    """Drop the finders of editable installs: they would import a module the tree lacks from another tree."""
    sys.meta_path[:] = [finder for finder in sys.meta_path
                        if not getattr(finder, "__module__", "").startswith("__editable__")]


def _foreign_modules(root: str) -> list[str]:
    """The loaded ``mrtpp`` (and, in revisions before one package, ``baselines``) modules that do not come from ``root``."""
    found = []
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] in ("mrtpp", "baselines"):
            origin = getattr(module, "__file__", None)
            if origin and not os.path.abspath(origin).startswith(root + os.sep):
                found.append(f"{name} from {origin}")
    return found


def _describe(load) -> dict:
    return {"name": load.name, "unit": load.unit, "per": int(load.per),
            "checked": bool(load.checked), "quick_reps": int(load.quick_reps),
            "full_reps": int(load.full_reps)}


def _answer(loads: dict, request: dict) -> dict:
    command, load = request.get("cmd"), loads.get(request.get("name"))
    if load is None:
        return {"error": f"no workload {request.get('name')!r}"}
    if command == "prepare":
        load.prepare()
        if load.warm_up:
            load.run()
        return {"ok": True}
    if command == "run":
        begin = time.perf_counter()
        load.run()
        return {"seconds": time.perf_counter() - begin}
    if command == "quality":
        return {"quality": load.quality()}
    return {"error": f"unknown command {command!r}"}


def main() -> None:
    """Serve requests until ``exit`` or the end of stdin."""
    channel = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    def send(message: dict) -> None:
        channel.write(json.dumps(message) + "\n")
        channel.flush()

    _isolate()
    import mrtpp

    root = os.path.dirname(os.path.dirname(os.path.abspath(mrtpp.__file__)))
    workloads_file = os.environ.get(WORKLOADS_FILE_ENV)
    if workloads_file:  # the driver's own workloads (mrtpp perf --large), run on this tree's code
        spec = importlib.util.spec_from_file_location("mrtpp_perf_driver_workloads", workloads_file)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        workloads = module.workloads
    elif os.path.isfile(os.path.join(root, "mrtpp", "perf", "workloads.py")):
        from mrtpp.perf.workloads import workloads
    else:
        from mrtpp.perf_workloads import workloads
    loads = {load.name: load for load in workloads()}
    foreign = _foreign_modules(root)
    if foreign:
        send({"error": "imported from outside the tree: " + ", ".join(foreign)})
        return
    send({"ready": True, "package": os.path.dirname(os.path.abspath(mrtpp.__file__)),
          "metrics": [_describe(load) for load in loads.values()]})
    for line in sys.stdin:
        request = json.loads(line)
        if request.get("cmd") == "exit":
            break
        try:
            answer = _answer(loads, request)
        except Exception:  # a failing workload is reported to the driver, which names it and stops
            answer = {"error": traceback.format_exc(limit=8)}
        foreign = _foreign_modules(root)
        send({"error": "imported from outside the tree: " + ", ".join(foreign)} if foreign else answer)


if __name__ == "__main__":
    main()
