"""Output file names: the whole grid name, made safe, one file per output (mrtpp/core/files.py)."""

import json
import re
import subprocess
import sys

import pandas as pd
import pytest

from mrtpp.maps import load_map, map_to_dict
from mrtpp.core.files import MAX_NAME_BYTES, output_path, safe_file_name
from mrtpp.report.tables import COLUMNS, write_tables
from mrtpp.report.vs_paper import write_table1_vs_paper
from repo_paths import REPO

GRID_OUTPUTS = (".csv", ".md", ".png", "-tradeoff.png", "-routes.png")
STORE_FILES = ("runs.sqlite", "runs.sqlite-wal", "runs.sqlite-shm", "runs.sqlite.lock")


def test_the_suffix_goes_after_the_whole_name():
    assert output_path("out", "bench-T500R50-limit0.002s", ".csv").name == "bench-T500R50-limit0.002s.csv"
    assert output_path("out", "bench-T500R50-limit0.002s", "-vs-paper.md").name == \
        "bench-T500R50-limit0.002s-vs-paper.md"
    assert output_path("out", "table1", ".png") == output_path("out", "table1", ".png")
    assert str(output_path("a/b", "g", ".csv")) == "a/b/g.csv"


@pytest.mark.parametrize("name", ["bench-T200R50-my map", "grid/with/slashes", "back\\slash", "a:b*c?d\"e<f>g|h",
                                  "tab\there", "new\nline", "nul\x00byte", "per%cent", "[rich] markup", "émoji 🤖",
                                  ".hidden", "-option", "..", "dots.in.the.name"])
def test_any_character_a_setting_can_produce_is_one_safe_file_name(name, tmp_path):
    safe = safe_file_name(name)
    assert all(c.isascii() and (c.isalnum() or c in "._+-%") for c in safe), safe
    assert not safe.startswith((".", "-")) and safe not in (".", "..")
    path = output_path(tmp_path, name, "-tradeoff.png")
    assert path.parent == tmp_path
    path.write_text("x")  # one file, directly in the folder
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_names_already_safe_are_kept_and_different_names_stay_different():
    for name in ("bench-T200R50", "table1", "bench-T200R50-paper-large-map", "bench-T6R2-limit5s-budget0.25s",
                 "best-known-T200R50", "cbba+warped_2"):
        assert safe_file_name(name) == name
    names = ["a b", "a_b", "a%20b", "a%b", "a/b", "a\\b", "a.b", "a-b", "a+b", "a%2Fb", ".a", "%2Ea"]
    assert len({safe_file_name(n) for n in names}) == len(names)


def test_long_names_are_cut_with_a_digest_and_stay_distinct():
    long = "bench-T200R50-" + "m" * 400
    other = "bench-T200R50-" + "m" * 399 + "n"
    spaced = "bench " * 80
    for name in (long, other, spaced):
        assert len(safe_file_name(name).encode()) <= MAX_NAME_BYTES
    assert safe_file_name(long) != safe_file_name(other)
    head = safe_file_name(spaced).rsplit("-", 1)[0]
    assert re.fullmatch(r"(?:[A-Za-z0-9._+-]|%[0-9A-F]{2})+", head)  # an %XX is never cut in two
    assert len(output_path("x", long, "-vs-paper.csv").name.encode()) <= 255


def test_bad_names_and_suffixes_are_refused():
    with pytest.raises(ValueError):
        safe_file_name("")
    with pytest.raises(ValueError):
        output_path("x", "grid", "/../escape.csv")


def _summary(instance: str) -> pd.DataFrame:
    rows = [{"group": "g", "instance": instance, "solver": solver, "trials": 1, "time_s_mean": 0.01,
             "time_s_std": 0.0, "dist_km_mean": 12.4, "dist_km_std": 0.0, "lb_km_mean": 12.1, "gap_pct_mean": 2.5,
             "best_known_km": 12.1, "gap_best_known_pct_mean": 2.5, "timeouts": 0, "crashes": 0, "infeasible": 0}
            for solver in ("auction", "lrca")]
    return pd.DataFrame(rows, columns=COLUMNS)


def test_tables_and_the_paper_comparison_of_a_dotted_name_do_not_overwrite_each_other(tmp_path):
    name = "bench-T500R50-limit0.002s"
    table = _summary("T500R50")
    written = [*write_tables(table, tmp_path, name), *write_table1_vs_paper(table, tmp_path, name)]
    assert [p.name for p in written] == [f"{name}.csv", f"{name}.md", f"{name}-vs-paper.csv", f"{name}-vs-paper.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)
    assert list(pd.read_csv(tmp_path / f"{name}.csv").columns) == COLUMNS  # not the comparison's columns


def _mrtpp(*args):
    result = subprocess.run([sys.executable, "-m", "mrtpp", *map(str, args)], capture_output=True, text=True,
                            cwd=REPO, timeout=600)
    assert result.returncode == 0, result.stderr
    return result


def test_every_output_of_real_grids_has_the_full_grid_name(tmp_path):
    """Three grids in one folder: a budget and limit with dots, a 2 ms limit, a map file with spaces and a comma."""
    geometry = map_to_dict(load_map("large"))
    geometry["obstacles"] = geometry["obstacles"][:-1]  # other content, so the map gives the grid its name
    odd_map = tmp_path / "my map, v1.0.json"
    odd_map.write_text(json.dumps(geometry))
    results = tmp_path / "results"
    common = ["--trials", "1", "--solvers", "lrca,auction", "--results", results]
    runs = {"bench-T30R5-limit0.5s-budget0.25s": ["--time-limit", "0.5", "--budget", "0.25"],
            "bench-T30R5-limit0.002s": ["--time-limit", "0.002"],
            "bench-T30R5-my map, v1.0-limit0.5s": ["--time-limit", "0.5", "--map", odd_map]}
    for grid, options in runs.items():
        _mrtpp("bench", "T30R5", *common, *options)
    listed = _mrtpp("report", "--results", results).stdout
    assert all(f"{grid}:" in listed for grid in runs), listed
    files = sorted(p.name for p in results.iterdir() if p.is_file() and p.name not in STORE_FILES)
    expected = sorted(f"{safe_file_name(grid)}{what}" for grid in runs for what in GRID_OUTPUTS)
    assert files == expected  # one file per output of each grid, none shared, none cut at a dot
    assert "bench-T30R5-my%20map%2C%20v1.0-limit0.5s.csv" in files
    for grid in runs:
        table = pd.read_csv(output_path(results, grid, ".csv"))
        assert list(table.columns) == COLUMNS and set(table["solver"]) == {"lrca", "auction"}
        assert f"Grid `{grid}`" in output_path(results, grid, ".md").read_text()
