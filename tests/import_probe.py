"""Import every module of a package in this interpreter and print, as JSON, the work their imports did.

Run as a script in a fresh interpreter: ``python tests/import_probe.py [PACKAGE_DIR]`` (default the
``mrtpp`` package; :mod:`test_imports` runs it). While the modules are imported, it records every
environment variable read or written (``os.environ``, so ``os.getenv`` too), every file opened or parsed
(``open``, ``io.open``, ``os.open``, ``pathlib.Path`` reads, ``tomllib``, ``sqlite3.connect``), every
folder listed (``os.listdir``, ``os.scandir``, ``Path.iterdir`` and ``glob``) and every matplotlib backend
chosen (``matplotlib.use``, ``pyplot.switch_backend``, a changed ``backend`` setting).

A call counts against the module of the package whose import runs the code that, directly or through a
library it called, made it; the output names that module and line, and the innermost line of the package
on the way when it is another. What Python's import machinery does to import a module, and what a
third-party module does while it is imported, count against nobody. Neither does what numba does to
declare a cached kernel (``@njit(cache=True)`` hashes the module's source file and checks that its cache
folder is writable, with no hook to put that off); a kernel compiled, or loaded from numba's cache, at
import does count.

Output: a JSON list of ``{"module", "line", "call"}``, one per distinct call and place, and one (line 0)
per module that cannot be imported at all or that changed matplotlib's backend setting.
"""

from __future__ import annotations

import builtins
import functools
import io
import json
import os
import pathlib
import pkgutil
import sqlite3
import sys
import tomllib
from importlib import import_module

IMPORT_MACHINERY = ("<frozen importlib._bootstrap>", "<frozen importlib._bootstrap_external>")
KERNEL_DECLARATION = (str(pathlib.Path("numba", "core", "dispatcher.py")), "enable_caching")
"""numba's method that sets up a cached kernel's cache as it is declared (see the module docstring)."""

package_dir = pathlib.Path(__file__).resolve().parents[1] / "mrtpp"
found: dict[tuple[str, int, str], None] = {}
recording = False
inside = 0
"""How many watched calls are running: a call made inside another (``read_text`` opening its file) is not
recorded again."""


def module_names(path: pathlib.Path, prefix: str) -> list[str]:
    """Every module under ``path`` by its dotted name, found without importing any of them."""
    names = []
    for info in pkgutil.iter_modules([str(path)], prefix):
        names.append(info.name)
        if info.ispkg:
            names += module_names(path / info.name.rsplit(".", 1)[1], info.name + ".")
    return names


def _module_of(filename: str) -> str | None:
    """The dotted name of the package's module in ``filename``, or None for a file outside the package."""
    try:
        relative = pathlib.Path(filename).resolve().relative_to(package_dir)
    except ValueError:
        return None
    parts = [package_dir.name, *relative.with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _blame(call: str) -> None:
    """Record ``call`` against the module being imported whose code made it (the outermost frame of the
    package below the import machinery); nothing when the import machinery, or numba declaring a kernel,
    is met before any frame of the package."""
    if not recording:
        return
    frame, inner, outer = sys._getframe(2), None, None
    while frame is not None and frame.f_code.co_filename not in IMPORT_MACHINERY:
        code = frame.f_code
        if code.co_filename.endswith(KERNEL_DECLARATION[0]) and code.co_name == KERNEL_DECLARATION[1]:
            return
        module = _module_of(code.co_filename)
        if module is not None:
            inner = inner or (module, frame.f_lineno)
            outer = (module, frame.f_lineno)
        frame = frame.f_back
    if outer is not None:
        via = f" (in {inner[0]} line {inner[1]})" if inner != outer else ""
        found[(*outer, call + via)] = None


def _watch(owner, name: str, describe) -> None:
    """Replace ``owner.name`` by a wrapper that records ``describe(*args)`` before each outermost call."""
    original = getattr(owner, name)

    @functools.wraps(original)
    def wrapper(*args, **kwargs):
        global inside
        if not inside:
            _blame(describe(*args))
        inside += 1
        try:
            return original(*args, **kwargs)
        finally:
            inside -= 1

    setattr(owner, name, wrapper)


def _argument(label: str):
    """Describe a call by its first argument: ``open('/etc/x')``, ``os.environ.get('HOME')``."""
    return lambda *args: f"{label}({args[0] if args else ''!r})"


def _key(label: str):
    """Describe a call of an ``os.environ`` method by the variable's name."""
    return lambda environ, *args: f"{label}({args[0] if args else ''!r})"


def _path(label: str):
    """Describe a call of a ``pathlib.Path`` method by the path."""
    return lambda path, *args: f"{label}({str(path)!r})"


def install() -> None:
    """Put every watch of the module docstring in place."""
    import matplotlib
    import matplotlib.pyplot

    environ = type(os.environ)
    for name, label in (("__getitem__", "os.environ[]"), ("__contains__", "in os.environ"),
                        ("get", "os.environ.get"), ("__setitem__", "os.environ[] ="),
                        ("__delitem__", "del os.environ[]")):
        _watch(environ, name, _key(label))
    _watch(builtins, "open", _argument("open"))
    _watch(io, "open", _argument("io.open"))
    for name in ("open", "listdir", "scandir"):
        _watch(os, name, _argument(f"os.{name}"))
    for name in ("read_text", "read_bytes", "open", "iterdir", "glob", "rglob"):
        _watch(pathlib.Path, name, _path(f"Path.{name}"))
    _watch(tomllib, "load", lambda *args: "tomllib.load")
    _watch(tomllib, "loads", lambda *args: "tomllib.loads")
    _watch(sqlite3, "connect", _argument("sqlite3.connect"))
    _watch(matplotlib, "use", _argument("matplotlib.use"))
    _watch(matplotlib.pyplot, "switch_backend", _argument("pyplot.switch_backend"))


def main() -> None:
    import matplotlib

    global package_dir, recording
    if len(sys.argv) > 1:
        package_dir = pathlib.Path(sys.argv[1]).resolve()
        sys.path.insert(0, str(package_dir.parent))
    names = [name for name in module_names(package_dir, package_dir.name + ".")
             if name != f"{package_dir.name}.__main__"]
    install()
    backend = dict.__getitem__(matplotlib.rcParams, "backend")
    recording = True
    for name in [package_dir.name, *names]:
        try:
            import_module(name)
        except Exception as err:  # named in the output: the test fails on it as on any import-time work
            found[(name, 0, f"import failed: {type(err).__name__}: {err}")] = None
        now = dict.__getitem__(matplotlib.rcParams, "backend")
        if now != backend:
            found[(name, 0, f"backend set to {now!r}")] = None
            backend = now
    recording = False
    print(json.dumps([{"module": m, "line": n, "call": c} for m, n, c in found]))


if __name__ == "__main__":
    main()
