"""Studies: every scenario file declares its kind, and `reproduce` reaches each kind through the registry."""

from __future__ import annotations

import pytest

from mrtpp.bench.study import STUDY_KINDS, load_study, read_scenario, study_class
from mrtpp.data_files import SCENARIO_DIR
from mrtpp.errors import InputError


@pytest.mark.parametrize("path", sorted(SCENARIO_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_every_packaged_scenario_declares_a_kind_its_study_loads(path):
    _, data = read_scenario(path)
    assert data["kind"] in STUDY_KINDS
    study = load_study(path)
    assert study.kind == data["kind"]
    keys = [getattr(cell, "key", cell) for cell in study.cells()]
    assert keys and (len(set(keys)) == len(keys) or path.stem == "table1")  # Table I lists T200R50 twice


def test_each_kind_resolves_to_a_class_of_that_kind():
    for kind in STUDY_KINDS:
        assert study_class(kind).kind == kind


def test_a_file_without_a_kind_is_a_grid_and_an_unknown_kind_is_an_input_error(tmp_path):
    grid = tmp_path / "mine.toml"
    grid.write_text('name = "mine"\ntrials = 2\n[[groups]]\ninstances = ["T6R2"]\n[[solvers]]\nname = "auction"\n')
    assert load_study(grid).kind == "grid"
    grid.write_text('kind = "banana"\n' + grid.read_text())
    with pytest.raises(InputError, match="banana"):
        load_study(grid)


def test_a_loader_refuses_a_scenario_of_another_kind(tmp_path):
    from mrtpp.bench.config import load_config

    with pytest.raises(InputError, match="paths"):
        load_config(SCENARIO_DIR / "paths.toml")


def test_a_grid_has_one_enumeration_of_its_cells_that_every_count_uses():
    from mrtpp.bench.config import RunKey, grid_rows, load_config
    from mrtpp.bench.estimate import estimate_seconds

    config = load_config("table1")
    cells = config.cells()
    keys = {cell.key for cell in cells}
    assert len(cells) == 18 * 10 * len(config.solvers) and len(keys) == 17 * 10 * len(config.solvers)
    assert estimate_seconds(config, [])[2] == len(keys)
    row = {"instance": "T200R50", "trial": 0, "solver": config.solvers[0].label,
           "config_hash": config.config_hash(config.solvers[0])}
    assert RunKey.of(row) in keys and RunKey.of(row) == tuple(row.values())
    assert sorted(r["grp"] for r in grid_rows(config, [row])) == ["Fixed Number of Robots", "Fixed Number of Tasks"]
