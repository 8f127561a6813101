"""The ``mrtpp`` command as a test runs it: a fresh interpreter, output captured; bad input checked."""

import subprocess
import sys

from repo_paths import REPO


def mrtpp(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mrtpp", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or REPO, timeout=300)


def assert_bad_input(result, *needles):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
