"""The README a newcomer reads: short, every table in it copied from a committed result file, every link
pointing at a file of the repository."""

import re

from repo_paths import REPO

README = (REPO / "README.md").read_text()


def _tables(text: str) -> list[tuple[str, list[str]]]:
    """Each ``<!-- table: FILE -->`` marker with the table rows that follow it."""
    found = []
    lines = text.splitlines()
    for k, line in enumerate(lines):
        marker = re.fullmatch(r"<!-- table: (\S+) -->", line.strip())
        if marker:
            rows = []
            for row in lines[k + 1:]:
                if not row.startswith("|"):
                    break
                rows.append(row.strip())
            found.append((marker.group(1), rows))
    return found


def test_the_readme_is_short():
    assert len(README.splitlines()) <= 220


def test_every_readme_table_is_a_table_of_its_result_file():
    tables = _tables(README)
    assert {path for path, _ in tables} >= {"results/table1/table1.md", "results/bench-T200R50.md"}
    for path, rows in tables:
        source = [line.strip() for line in (REPO / path).read_text().splitlines()]
        assert len(rows) > 2, path
        start = source.index(rows[0])
        assert source[start:start + len(rows)] == rows, f"README's table differs from {path}"


def test_every_link_and_named_file_of_the_readme_exists():
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    named = re.findall(r"`((?:docs|examples|results|mrtpp|baselines|tests)/[\w./-]+)`", README)
    missing = [path for path in targets + named if not path.startswith("http") and not (REPO / path).exists()]
    assert missing == []


def test_the_readme_has_a_quick_start_for_each_kind_of_user():
    for heading in ("**Reproduce the paper.**", "**Benchmark your own solver.**", "**Your own map or instances.**",
                    "**Scale to a cluster.**"):
        assert heading in README
