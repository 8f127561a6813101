"""The repository is self-contained: no text in it points a reader outside it or to an issue number.

What a reader needs is in the repository's own ``docs/``. The scan covers every text file of the
checkout, whether committed or new, that git does not ignore (``git ls-files --cached --others
--exclude-standard``; a plain walk without ``.git``, ``.venv`` and ``results/cache`` when git is not
available). Text files are those ending in ``.py``, ``.md``, ``.toml``, ``.cfg``, ``.txt``, ``.yml``,
``.yaml``, ``.cff`` or ``.sh``, and ``Makefile`` and ``LICENSE``. A line fails when:

1. it refers to an issue by number ("issue" followed by a number, or ``#`` and a number);
2. it names one of the documents kept outside the repository: the ``docs`` or ``paper`` folder of
   ``../shared``, or one of the file names there (:data:`OUTSIDE_DOCUMENT`);
3. it names the ``../shared`` folder itself, outside ``tests/`` and outside the generated reports in
   ``results/``. That folder holds data that may not be redistributed: the paper's maps, the example
   instance, the fixtures built on them and the Neural A* checkpoint. Tests load those files through
   the ``shared_dir`` fixture of ``tests/conftest.py`` and skip without them, so ``tests/`` may name the
   folder. The reports under ``results/`` (every file but a ``README.md``) are written by mrtpp and
   record their run's commands and map paths verbatim. Everything else must not send a reader there;
4. ``README.md`` or a page of ``docs/`` says "today" or "this session", which go stale as soon as they
   are committed.
"""

import re
import subprocess
from pathlib import Path

from repo_paths import REPO

TEXT_SUFFIXES = {".py", ".md", ".toml", ".cfg", ".txt", ".yml", ".yaml", ".cff", ".sh"}
TEXT_NAMES = {"Makefile", "LICENSE"}
SKIPPED_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".hypothesis"}

ISSUE = re.compile(r"\bissues?\s*(?:#|no\.?\s*)?\d+|(?<![\w&])#\d+\b", re.IGNORECASE)
OUTSIDE_DOCUMENT = re.compile(
    r"shared/(?:docs|paper)\b|reference[-_ ]behaviou?r|\b(?:design|toolchain|style)\.md\b|mrtpp[-]paper",
    re.IGNORECASE)
SHARED_FOLDER = re.compile(r"\.\./shared\b")
STALE_TIME = re.compile(r"\btoday\b|\bthis session\b", re.IGNORECASE)


def text_files() -> list[str]:
    """Repository-relative paths of the text files to scan."""
    try:
        listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                                capture_output=True, text=True, check=True).stdout.splitlines()
    except (OSError, subprocess.CalledProcessError):
        listed = [str(p.relative_to(REPO)) for p in REPO.rglob("*")
                  if p.is_file() and not SKIPPED_DIRS & set(p.relative_to(REPO).parts)
                  and not str(p.relative_to(REPO)).startswith("results/cache")]
    return sorted(name for name in set(listed)
                  if (Path(name).suffix in TEXT_SUFFIXES or Path(name).name in TEXT_NAMES)
                  and (REPO / name).is_file())


def may_name_shared_folder(name: str) -> bool:
    """Rule 3: the tests, and the generated reports under ``results/`` (not their README files)."""
    return name.startswith("tests/") or (name.startswith("results/") and Path(name).name != "README.md")


def findings(name: str, text: str) -> list[str]:
    """Every line of ``text`` (the file ``name``) that breaks a rule, as ``file:line: rule: line``."""
    found = []
    stale_checked = name == "README.md" or name.startswith("docs/")
    for number, line in enumerate(text.splitlines(), start=1):
        rules = [("issue number", ISSUE), ("document outside the repository", OUTSIDE_DOCUMENT)]
        if not may_name_shared_folder(name):
            rules.append(("../shared folder", SHARED_FOLDER))
        if stale_checked:
            rules.append(("time word that goes stale", STALE_TIME))
        for rule, pattern in rules:
            if pattern.search(line):
                found.append(f"{name}:{number}: {rule}: {line.strip()[:120]}")
    return found


def test_the_rules_catch_what_they_are_for():
    n = "4" + "2"
    assert findings("mrtpp/x.py", f"a fix (issue {n})") and findings("mrtpp/x.py", f"see #{n}")
    assert findings("mrtpp/x.py", "see ../shared/" + "docs/" + "reference-" + "behaviour.md")
    assert findings("tests/test_x.py", "see " + "design" + ".md") and findings("tests/test_x.py", f"issue {n}")
    assert findings("README.md", "maps in ../shared/data") and findings("results/t/README.md", "in ../shared")
    assert findings("docs/a.md", "measured to" + "day")
    assert not findings("tests/test_x.py", "shared_dir / 'data' is ../shared/data")
    assert not findings("results/paths.md", "Command: `mrtpp reproduce paths --map small=../shared/data/m.json`")
    assert not findings("mrtpp/x.py", 'colour = "#4d4d4d"; equation (3); Table I; [40]')


def test_no_text_points_outside_the_repository_or_to_an_issue():
    problems = []
    for name in text_files():
        try:
            text = (REPO / name).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        problems += findings(name, text)
    assert not problems, "\n".join(problems)


DOCS_POINTER = re.compile(r"docs/(?P<page>[\w-]+\.md)[^,'\n]*,\s*'(?P<section>[^']+)'")


def test_pointers_into_docs_name_existing_sections():
    """A pointer ``docs/<page>.md, '<section>'`` names a page of ``docs/`` and one of its headings."""
    problems = []
    for name in text_files():
        text = (REPO / name).read_text(encoding="utf-8", errors="replace")
        for match in DOCS_POINTER.finditer(text):
            page = REPO / "docs" / match["page"]
            section = " ".join(match["section"].split())
            headings = ({line.lstrip("#").strip() for line in page.read_text().splitlines() if line.startswith("#")}
                        if page.is_file() else set())
            if section not in headings:
                line = text.count("\n", 0, match.start()) + 1
                problems.append(f"{name}:{line}: no section '{section}' in docs/{match['page']}")
    assert not problems, "\n".join(problems)
