"""Importing any module of mrtpp does no work: it reads no environment variable, opens or parses no file,
lists no folder and chooses no matplotlib backend (:mod:`import_probe`, in a fresh interpreter)."""

import json
import subprocess
import sys
import textwrap

from repo_paths import REPO

PROBE = REPO / "tests" / "import_probe.py"


def probe(*args) -> list[dict]:
    """What :mod:`import_probe` records in a fresh interpreter, importing mrtpp or the package ``args`` names."""
    result = subprocess.run([sys.executable, str(PROBE), *map(str, args)], capture_output=True, text=True,
                            cwd=REPO, timeout=600)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_importing_every_module_of_mrtpp_does_no_work():
    work = probe()
    assert not work, "import-time work:\n" + "\n".join(f"{w['module']} line {w['line']}: {w['call']}" for w in work)


def test_the_probe_names_the_module_and_the_call_of_each_kind_of_work(tmp_path):
    """A package of its own shows what the probe catches, and what it leaves to Python and to libraries."""
    package = tmp_path / "planted"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "data.txt").write_text("x")
    (package / "reads.py").write_text(textwrap.dedent("""\
        import os
        from pathlib import Path

        HOME = os.environ.get("PLANTED_HOME")
        TEXT = (Path(__file__).parent / "data.txt").read_text()
        """))
    (package / "draws.py").write_text(textwrap.dedent("""\
        import matplotlib

        matplotlib.use("Agg")
        """))
    (package / "helpers.py").write_text(textwrap.dedent("""\
        import tomllib


        def settings():
            return tomllib.loads("a = 1")
        """))
    (package / "uses.py").write_text(textwrap.dedent("""\
        import numpy  # what numpy does while it is imported is numpy's
        from numba import njit

        from planted.helpers import settings

        SETTINGS = settings()


        @njit(cache=True)  # declared, not compiled: no work
        def twice(x):
            return 2 * x


        def later():
            return open(__file__).read()  # at call time: no work
        """))
    found = {(w["module"], w["line"], w["call"]) for w in probe(package)}
    assert found == {
        ("planted.reads", 4, "os.environ.get('PLANTED_HOME')"),
        ("planted.reads", 5, f"Path.read_text({str(package / 'data.txt')!r})"),
        ("planted.draws", 3, "matplotlib.use('Agg')"),
        ("planted.draws", 0, "backend set to 'Agg'"),
        ("planted.uses", 6, "tomllib.loads (in planted.helpers line 5)"),
    }, found
