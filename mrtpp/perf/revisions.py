"""Source trees for ``mrtpp perf``: the working tree of the checkout and any revision of its history.

A revision is extracted with ``git archive`` into ``<checkout>/results/cache/perf-revisions/<commit>/``
(results and tests left out) and kept there: a commit never changes, so a later check reuses the tree
and the numba cache compiled inside it.
"""

from __future__ import annotations

import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

import mrtpp
from mrtpp.core.errors import InputError

CODE_PATHS = ("mrtpp", "pyproject.toml")  # what decides the measured code
_MARKER = ".mrtpp-perf-tree"


class HistoryUnavailable(InputError):
    """No git checkout, no git, or a revision the history does not hold."""


def checkout_root() -> Path:
    """The git checkout the running ``mrtpp`` package is imported from.

    Raises
    ------
    InputError
        When the package is not run from a git checkout (a plain ``pip install``): there is no history
        to compare with.
    """
    root = Path(mrtpp.__file__).resolve().parents[1]
    if not (root / ".git").exists():
        raise HistoryUnavailable(f"mrtpp runs from {root / 'mrtpp'}, which is not in a git checkout; a side-by-side "
                                 "perf comparison needs the repository (git clone, then pip install -e .)")
    return root


def _git(root: Path, *args: str) -> str:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise HistoryUnavailable("git is not on PATH; a side-by-side perf comparison needs it") from None
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        raise InputError(f"git {' '.join(args)}: {lines[-1] if lines else 'failed'}")
    return done.stdout.strip()


def resolve(root: Path, revision: str) -> str:
    """The full commit id of ``revision`` (a commit id, tag, branch or ``HEAD~1``) in ``root``'s history."""
    try:
        return _git(root, "rev-parse", "--verify", "--quiet", f"{revision}^{{commit}}")
    except InputError:
        shallow = _git(root, "rev-parse", "--is-shallow-repository") == "true"
        raise HistoryUnavailable(f"revision {revision!r} is not in the history of {root}"
                         + (" (a shallow clone: git fetch --unshallow)" if shallow else "")) from None


def code_is_committed(root: Path) -> bool:
    """Whether the measured code (:data:`CODE_PATHS`) in the working tree equals ``HEAD``, untracked files included."""
    return _git(root, "status", "--porcelain", "--", *CODE_PATHS) == ""


def extract(root: Path, commit: str, cache_dir: Path | None = None) -> Path:
    """The source tree of ``commit`` (a full id from :func:`resolve`), extracted once and reused."""
    cache_dir = Path(cache_dir) if cache_dir is not None else root / "results" / "cache" / "perf-revisions"
    tree = cache_dir / commit
    if (tree / _MARKER).exists():
        return tree
    cache_dir.mkdir(parents=True, exist_ok=True)
    partial = Path(tempfile.mkdtemp(prefix=f".{commit[:12]}-", dir=cache_dir))
    archive = subprocess.Popen(["git", "-C", str(root), "archive", "--format=tar", commit, "--", ".",
                                ":(exclude)results", ":(exclude)tests"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
    try:
        with tarfile.open(fileobj=archive.stdout, mode="r|") as stream:
            stream.extractall(partial, filter="data")
    finally:
        archive.stdout.close()
        error = archive.stderr.read().decode(errors="replace").strip()
        archive.wait()
    if archive.returncode != 0:
        shutil.rmtree(partial, ignore_errors=True)
        raise InputError(f"git archive {commit[:12]}: {error or 'failed'}")
    (partial / _MARKER).write_text(commit + "\n")
    shutil.rmtree(tree, ignore_errors=True)
    partial.rename(tree)
    return tree
