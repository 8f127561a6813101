"""Studies: every scenario file declares its kind, and `reproduce` reaches each kind through the registry."""

from __future__ import annotations

import pytest

from mrtpp.core.registry import STUDY_KINDS
from mrtpp.core.study import load_study, read_scenario, study_class
from mrtpp.core.data import SCENARIO_DIR
from mrtpp.core.errors import InputError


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
    from mrtpp.harness.config import load_config

    with pytest.raises(InputError, match="paths"):
        load_config(SCENARIO_DIR / "paths.toml")


def test_a_grid_has_one_enumeration_of_its_cells_that_every_count_uses():
    from mrtpp.harness.config import RunKey, grid_rows, load_config
    from mrtpp.harness.estimate import estimate_seconds

    config = load_config("table1")
    cells = config.cells()
    keys = {cell.key for cell in cells}
    assert len(cells) == 18 * 10 * len(config.solvers) and len(keys) == 17 * 10 * len(config.solvers)
    assert estimate_seconds(config, [])[2] == len(keys)
    row = {"instance": "T200R50", "trial": 0, "solver": config.solvers[0].label,
           "config_hash": config.config_hash(config.solvers[0])}
    assert RunKey.of(row) in keys and RunKey.of(row) == tuple(row.values())
    assert sorted(r["grp"] for r in grid_rows(config, [row])) == ["Fixed Number of Robots", "Fixed Number of Tasks"]


class QuietUi:
    """A :class:`mrtpp.core.study.StudyUi` that shows nothing."""

    def note(self, text):
        pass

    def say(self, text):
        pass

    def table(self, title, columns, rows, no_wrap=False):
        pass

    def progress(self):
        from contextlib import nullcontext
        from types import SimpleNamespace

        return nullcontext(SimpleNamespace(add_task=lambda *a, **k: 0, update=lambda *a, **k: None))


def test_every_study_declares_the_options_it_takes():
    from mrtpp.core.study import OPTION_FLAGS

    declared = [study_class(kind).options for kind in STUDY_KINDS]
    assert all(options <= set(OPTION_FLAGS) for options in declared)
    assert set().union(*declared) == set(OPTION_FLAGS)  # every option is some study's


@pytest.mark.parametrize("study, given, flag, kind", [
    ("table1", {"queries": 5}, "--queries", "a grid"),
    ("table1", {"maps": ("large=small",)}, "--map", "a grid"),
    ("paths", {"trials": 2}, "--trials", "a paths study"),
    ("paths", {"workers": 1}, "--workers", "a paths study"),
    ("paths", {"solvers": ("auction",)}, "--solvers", "a paths study"),
    ("paths", {"scheduler": "tcp://host:8786"}, "--scheduler", "a paths study"),
    ("scaling", {"workers": 2}, "--workers", "a scaling study"),
    ("scaling", {"retry_failed": True}, "--retry-failed", "a scaling study"),
    ("anytime", {"matrix_workers": 2}, "--matrix-workers", "an anytime study"),
    ("anytime", {"budget_s": 1.0}, "--budget", "an anytime study"),
])
def test_an_option_the_study_does_not_take_is_an_error_naming_it(study, given, flag, kind, tmp_path):
    from mrtpp.core.study import ReproduceOptions, reproduce_study

    with pytest.raises(InputError) as raised:
        reproduce_study(study, ReproduceOptions(results_dir=tmp_path, **given), QuietUi())
    assert str(raised.value) == f"{flag} does not apply to study '{study}' ({kind})"
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("study, listed", [
    ("scaling", "(its solvers: auction, lrca, cbba-warped, lkh3-minmax, ortools-minmax, auction-ls)"),
    ("table1", "ortools, lkh3"),
])
def test_an_unknown_solver_is_an_error_listing_the_studys(study, listed, tmp_path):
    from mrtpp.core.study import ReproduceOptions, reproduce_study

    with pytest.raises(InputError, match=f"--solvers: no solver 'magic' in study '{study}'") as raised:
        reproduce_study(study, ReproduceOptions(results_dir=tmp_path, solvers=("auction", "magic")), QuietUi())
    assert listed in str(raised.value)


def test_scaling_builds_matrices_with_matrix_workers_and_runs_only_the_named_solvers(tmp_path, monkeypatch):
    import mrtpp.studies.scaling as scaling
    from mrtpp.core.study import ReproduceOptions, reproduce_study

    seen = {}
    monkeypatch.setattr(scaling, "compare_on_table1", lambda records, **kw: seen.update(compare=kw["workers"]))
    monkeypatch.setattr(scaling, "run_scaling", lambda config, records, **kw: seen.update(config=config, **kw))
    monkeypatch.setattr(scaling.ScalingStudy, "report", lambda self, *args: [])
    options = ReproduceOptions(results_dir=tmp_path, matrix_workers=3, solvers=("lrca", "auction"))
    assert reproduce_study("scaling", options, QuietUi()) == 0
    assert [entry.name for entry in seen["config"].solvers] == ["auction", "lrca"]  # in the scenario's order
    assert seen["workers"] == 3 and seen["compare"] == 3


def test_anytime_runs_only_the_named_anytime_and_beside_solvers(tmp_path, monkeypatch):
    import mrtpp.studies.anytime as anytime
    from mrtpp.core.study import ReproduceOptions, reproduce_study

    (tmp_path / "grid.toml").write_text('name = "tiny"\ntrials = 1\ntime_limit_s = 20\nbudget_s = 1\n'
                                        '[[groups]]\ninstances = ["T10R2"]\n[[solvers]]\nname = "auction"\n')
    path = tmp_path / "tiny-anytime.toml"
    path.write_text(f'kind = "anytime"\ngrid = "{tmp_path / "grid.toml"}"\ninstances = ["T10R2"]\nbudgets_s = [0.2]\n'
                    'seeds = [0]\nanytime = ["ortools-minmax", "lkh3-minmax"]\nbeside = ["auction", "lrca"]\n')
    seen = {}
    monkeypatch.setattr(anytime, "run_anytime", lambda config, records, **kw: seen.update(config=config, **kw))
    monkeypatch.setattr(anytime.AnytimeStudy, "report", lambda self, *args: [])
    options = ReproduceOptions(results_dir=tmp_path / "r", workers=1, solvers=("lkh3-minmax", "lrca"))
    assert reproduce_study(path, options, QuietUi()) == 0
    assert (seen["config"].anytime, seen["config"].beside, seen["workers"]) == (("lkh3-minmax",), ("lrca",), 1)
    with pytest.raises(InputError, match=r"its solvers: ortools-minmax, lkh3-minmax, auction, lrca\)"):
        reproduce_study(path, ReproduceOptions(results_dir=tmp_path / "r", solvers=("cbba",)), QuietUi())
