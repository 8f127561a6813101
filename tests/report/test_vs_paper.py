"""The paper's Table I and Fig. 3 beside ours (mrtpp/report/vs_paper.py): numbers, ratios and claims."""

import hashlib

import numpy as np
import pandas as pd
import pytest

from mrtpp.experiments.paths import SUMMARY_COLUMNS
from mrtpp.core.errors import InputError
from mrtpp.report.paths import write_paths_report
from mrtpp.report.tables import COLUMNS
from mrtpp.report.vs_paper import (
    PAPER_DIR,
    PAPER_PLANNERS,
    PAPER_SOLVERS,
    compare_fig3,
    compare_table1,
    fig3_claims,
    load_paper_fig3,
    load_paper_table1,
    table1_claims,
    write_table1_vs_paper,
)

ROBOTS = "Fixed Number of Robots"


def summary_row(instance, solver, time_s, dist_km, group=ROBOTS, trials=3, timeouts=0, crashes=0, infeasible=0,
                time_std=0.0, dist_std=0.0):
    """One line of a :func:`mrtpp.report.tables.summarise` table."""
    return {"group": group, "instance": instance, "solver": solver, "trials": trials, "time_s_mean": time_s,
            "time_s_std": time_std, "dist_km_mean": dist_km, "dist_km_std": dist_std, "lb_km_mean": 12.0,
            "gap_pct_mean": 100 * (dist_km / 12.0 - 1), "best_known_km": 12.1,
            "gap_best_known_pct_mean": 100 * (dist_km / 12.1 - 1), "timeouts": timeouts, "crashes": crashes,
            "infeasible": infeasible}


def as_our_table(paper: pd.DataFrame) -> pd.DataFrame:
    """The paper's Table I as if it were our run: 10 trials, CBBA's runs past 600 s as timeouts."""
    rows = [summary_row(r.instance, r.solver, r.time_s_mean, r.dist_km_mean, group=r.group, trials=10,
                        timeouts=10 if r.solver == "cbba" else 0, time_std=r.time_s_std, dist_std=r.dist_km_std)
            for r in paper.itertuples()]
    return pd.DataFrame(rows, columns=COLUMNS)


def changed(table, changes):
    """A copy of ``table`` with ``(instance, solver, column, value)`` changes applied."""
    table = table.copy()
    for instance, solver, column, value in changes:
        table.loc[(table["instance"] == instance) & (table["solver"] == solver), column] = value
    return table


def verdicts(claims):
    return [claim.holds for claim in claims]


@pytest.fixture(scope="module")
def paper():
    return load_paper_table1()


@pytest.fixture(scope="module")
def fig3():
    return load_paper_fig3()


def test_paper_table1_is_complete_in_our_names(paper):
    assert len(paper) == 18 * 6
    assert paper.groupby(["group", "instance"]).ngroups == 18
    assert set(paper["solver"]) == set(PAPER_SOLVERS)
    proposed = paper[(paper["instance"] == "T500R50") & (paper["solver"] == "auction")].iloc[0]
    assert (proposed.time_s_mean, proposed.time_s_std, proposed.dist_km_mean) == (1.18, 0.11, 14.52)
    fig3 = load_paper_fig3()
    assert set(fig3["planner"]) == set(PAPER_PLANNERS) and len(fig3) == 15


# SHA-256 of ../shared/data/paper-table1.csv and paper-fig3.csv, from which the packaged files were copied
SHARED_SHA256 = {"table1.csv": "f10061e2dd62e2998f1d64abc71c6becf5452ea92c58bc894738465132a06d01",
                 "fig3.csv": "2da867a65424ff0438287d9fa4cd2cdf9cbcc6cc27fe809766620f3cbc628fc9"}


def test_paper_files_are_the_released_data_byte_for_byte():
    for name, digest in SHARED_SHA256.items():
        assert hashlib.sha256((PAPER_DIR / name).read_bytes()).hexdigest() == digest, name


def test_bad_paper_file_is_one_line_naming_file_and_row(tmp_path):
    path = tmp_path / "table1.csv"
    path.write_text("group,instance,solver,time_s_mean,time_s_std,dist_km_mean,dist_km_std\n"
                    "g,T10R2,auction,0.1,0.0,12.0,0.1\ng,T10R2,lrca,fast,0.0,12.0,0.1\n")
    with pytest.raises(InputError, match=r"table1.csv: row 3: 'time_s_mean' must be a non-negative number"):
        load_paper_table1(path)
    path.write_text("group,instance,solver\ng,T10R2,auction\n")
    with pytest.raises(InputError, match="table1.csv: missing column 'time_s_mean'"):
        load_paper_table1(path)


def test_comparison_has_the_paper_numbers_and_the_ratio(paper):
    table = pd.DataFrame([summary_row("T500R50", "auction", 0.59, 15.972),
                          summary_row("T500R50", "ortools-minmax", 10.0, 13.0),
                          summary_row("T30R5", "auction", 0.001, 12.5)], columns=COLUMNS)
    compared = compare_table1(table, paper)
    assert len(compared) == 1
    r = compared.iloc[0]
    assert (r.paper_time_s_mean, r.paper_dist_km_mean, r.paper_dist_km_std) == (1.18, 14.52, 1.34)
    assert r.time_ratio == pytest.approx(0.5) and r.dist_ratio == pytest.approx(1.1)
    assert r.paper_group == ROBOTS


def test_means_beyond_the_papers_std_are_flagged_and_listed(tmp_path, paper):
    """Paper T500R50: auction 1.18 ± 0.11 s, lrca 2.13 ± 0.12 s; both 14.52 ± 1.34 km."""
    table = pd.DataFrame([summary_row("T500R50", "auction", 0.59, 15.972),
                          summary_row("T500R50", "lrca", 2.2, 14.0)], columns=COLUMNS)
    compared = compare_table1(table, paper).set_index("solver")
    assert (compared.loc["auction", "time_beyond_std"], compared.loc["auction", "dist_beyond_std"]) == (-1, 1)
    assert (compared.loc["lrca", "time_beyond_std"], compared.loc["lrca", "dist_beyond_std"]) == (0, 0)
    text = write_table1_vs_paper(table, tmp_path, "grid")[1].read_text()
    assert ("- `auction`: time on 1 of 1 (0 above, 1 below): T500R50 (−590 ms); largest route on 1 of 1 "
            "(1 above, 0 below): T500R50 (+1.45 km).") in text
    assert "- `lrca`: time on 0 of 1; largest route on 0 of 1." in text
    assert "| 0.59 ± 0 ▼ |" in text and "| 15.97 ± 0.00 ▲ |" in text
    assert (compare_table1(as_our_table(paper), paper)[["time_beyond_std", "dist_beyond_std"]] == 0).all().all()


def test_t200r50_matches_its_own_group_or_both(paper):
    same = compare_table1(pd.DataFrame([summary_row("T200R50", "lrca", 0.0041, 12.36)], columns=COLUMNS), paper)
    assert list(same["paper_group"]) == [ROBOTS] and same["time_ratio"].iloc[0] == pytest.approx(0.01)
    bench = compare_table1(pd.DataFrame([summary_row("T200R50", "lrca", 0.0041, 12.36, group="")],
                                        columns=COLUMNS), paper)
    assert sorted(bench["paper_group"]) == ["Fixed Number of Robots", "Fixed Number of Tasks"]
    assert sorted(bench["paper_dist_km_mean"]) == [12.33, 12.36]


def test_an_instance_matched_in_both_paper_groups_is_listed_with_each_group(tmp_path, paper):
    """Paper T200R50 lrca: 0.41 ± 0.02 s in Fixed Number of Tasks, 0.41 ± 0.01 s in Fixed Number of Robots."""
    table = pd.DataFrame([summary_row("T200R50", "lrca", 0.01, 12.34, group="")], columns=COLUMNS)
    text = write_table1_vs_paper(table, tmp_path, "bench")[1].read_text()
    assert ("- `lrca`: time on 2 of 2 (0 above, 2 below): T200R50 in Fixed Number of Tasks (−400 ms), "
            "T200R50 in Fixed Number of Robots (−400 ms); largest route on 0 of 2.") in text


def test_vs_paper_files_only_for_grids_with_paper_instances(tmp_path, paper):
    table = pd.DataFrame([summary_row("T500R50", s, t, d) for s, t, d in
                          (("auction", 0.005, 14.0), ("lrca", 0.0095, 14.0), ("cbba", 1.2, 14.3))], columns=COLUMNS)
    written = write_table1_vs_paper(table, tmp_path, "grid")
    assert [p.name for p in written] == ["grid-vs-paper.csv", "grid-vs-paper.md"]
    text = written[1].read_text()
    assert "| T500R50 | auction | 1.18 ± 0.11 |" in text and "14.52 ± 1.34" in text
    assert "**holds**: At T500R50" in text and "LRCA / proposed time: 1.90 (paper: 1.81)" in text
    assert "Table I instances not in this run" in text and "T200R20" in text
    assert pd.read_csv(written[0])["time_ratio"].notna().all()
    other = pd.DataFrame([summary_row("T30R5", "auction", 0.001, 12.5)], columns=COLUMNS)
    assert write_table1_vs_paper(other, tmp_path, "small") == []
    assert not (tmp_path / "small-vs-paper.md").exists()


def test_claims_on_the_papers_own_numbers(paper):
    claims = table1_claims(as_our_table(paper), paper)
    # The paper's own table: the proposed method is not the fastest on T200R80-R100 and T400R50-T500R50.
    assert verdicts(claims) == [False, True, True, True, True, True, True, True, True]
    assert "Fastest of the paper's methods on 12 of 18" in claims[0].evidence
    assert "T200R80: `milp-lkh3` 580 ms against 640 ms" in claims[0].evidence
    assert "LRCA / proposed time: 1.81" in claims[2].evidence
    assert all(claim.verdict in ("holds", "does not hold") for claim in claims)


def test_each_table1_claim_can_fail(paper):
    base = as_our_table(paper)
    fastest = base.copy()
    fastest.loc[fastest["solver"] == "auction", "time_s_mean"] = 1e-3
    assert table1_claims(fastest, paper)[0].holds is True

    cases = {
        1: [("T300R50", "auction", "dist_km_mean", 14.6), ("T300R50", "lrca", "dist_km_mean", 14.6)],
        2: [("T500R50", "lrca", "time_s_mean", 1.3)],
        3: [("T150R50", "cbba", "timeouts", 0)],
        4: [("T250R50", "lrca", "dist_km_mean", 12.5)],
        5: [("T200R20", "lrca", "time_s_mean", 0.15), ("T200R100", "lrca", "time_s_mean", 1.8)],
        6: [("T100R50", "lrca", "time_s_mean", 0.35), ("T150R50", "lrca", "time_s_mean", 0.528),
            ("T250R50", "lrca", "time_s_mean", 0.966), ("T300R50", "lrca", "time_s_mean", 1.188),
            ("T350R50", "lrca", "time_s_mean", 1.386), ("T400R50", "lrca", "time_s_mean", 1.62),
            ("T450R50", "lrca", "time_s_mean", 1.9)],
        7: [("T500R50", "ortools", "time_s_mean", 2.0)],
    }
    for index, changes in cases.items():
        claims = table1_claims(changed(base, changes), paper)
        assert claims[index].holds is False, claims[index]
        assert [c.holds for k, c in enumerate(claims) if k not in (0, index)] == [True] * 7, index
    assert "T300R50: `lkh3` 14.42 km against 14.60 km (paper std 0.04)" in table1_claims(
        changed(base, cases[1]), paper)[1].evidence

    swapped = base.copy()
    cbba, milp = swapped["solver"] == "cbba", swapped["solver"] == "milp-lkh3"
    swapped.loc[cbba, "dist_km_mean"], swapped.loc[milp, "dist_km_mean"] = (
        swapped.loc[milp, "dist_km_mean"].to_numpy(), swapped.loc[cbba, "dist_km_mean"].to_numpy())
    assert table1_claims(swapped, paper)[8].holds is False


def test_claims_not_checked_without_what_they_need(paper):
    table = pd.DataFrame([summary_row("T200R50", "auction", 0.002, 12.3),
                          summary_row("T200R50", "cbba", 0.3, 12.4)], columns=COLUMNS)
    claims = table1_claims(table, paper)
    assert [claim.holds for claim in claims] == [True, True, None, False, None, None, None, None, None]
    assert claims[2].verdict == "not checked" and claims[2].markdown().startswith("- *not checked*:")
    assert "0 of 3 CBBA runs on 1 instance hit the limit" in claims[3].evidence


def as_our_paths(fig3: pd.DataFrame) -> pd.DataFrame:
    """The paper's Fig. 3 as our summary: 1,000 tests, Neural A* failing every large-map query."""
    rows = []
    for r in fig3.itertuples():
        failures = 1000 if (r.env, r.planner) == ("large", "neural-astar") else 0
        rows.append({"env": r.env, "planner": r.planner, "tests": 1000, "time_ms_mean": r.time_ms_mean,
                     "time_ms_median": r.time_ms_mean, "length_m_mean": r.length_m_mean, "failures": failures,
                     "over_optimum_pct_mean": np.nan, "over_optimum_pct_max": np.nan, "collisions": 0})
    return pd.DataFrame(rows).reindex(columns=SUMMARY_COLUMNS)


def test_fig3_comparison_and_claims_on_the_papers_numbers(fig3):
    ours = as_our_paths(fig3)
    ours.loc[(ours["env"] == "small") & (ours["planner"] == "ovs"), "time_ms_mean"] = 0.0304
    compared = compare_fig3(ours, fig3)
    small_ovs = compared[(compared["env"] == "small") & (compared["planner"] == "ovs")].iloc[0]
    assert small_ovs.paper_time_ms_mean == 3.04 and small_ovs.time_ratio == pytest.approx(0.01)
    assert small_ovs.length_ratio == pytest.approx(1.0)
    claims = fig3_claims(as_our_paths(fig3), fig3)
    assert verdicts(claims) == [True] * 7
    assert "paper: small 3.0x, medium 3.3x, large 7.0x" in claims[2].evidence
    assert "within 6.6%" in claims[6].statement


def test_each_fig3_claim_can_fail(fig3):
    def claims_with(env, planner, column, value):
        table = as_our_paths(fig3)
        table.loc[(table["env"] == env) & (table["planner"] == planner), column] = value
        return fig3_claims(table, fig3)

    assert verdicts(claims_with("medium", "jps", "time_ms_mean", 5.0))[0] is False
    assert verdicts(claims_with("large", "ovs", "time_ms_mean", 12.0))[1] is False
    assert verdicts(claims_with("medium", "neural-astar", "time_ms_mean", 20.0))[2] is False
    assert verdicts(claims_with("large", "jps", "length_m_mean", 2770.0))[3] is False
    assert verdicts(claims_with("small", "ovs", "length_m_mean", 32.0))[4] is False
    assert verdicts(claims_with("large", "neural-astar", "failures", 10))[5] is False
    assert verdicts(claims_with("small", "ovs", "length_m_mean", 36.0))[6] is False
    missing = fig3_claims(as_our_paths(fig3).query("planner != 'neural-astar'"), fig3)
    assert missing[5].holds is None


def test_paths_report_writes_the_paper_comparison(tmp_path, fig3):
    written = write_paths_report(as_our_paths(fig3), tmp_path)
    names = [p.name for p in written]
    assert names[-2:] == ["paths-vs-paper.csv", "paths-vs-paper.md"]
    text = (tmp_path / "paths-vs-paper.md").read_text()
    assert "| large | neural-astar | 1500 | 1500 | 1.00 | 3499.99 | 3499.99 | 1.00 | 1000 of 1000 |" in text
    assert text.count("**holds**") == 7


def test_ranking_uses_the_ranked_solvers_of_the_run(paper):
    base = as_our_table(paper).query("solver in ('auction', 'milp-lkh3', 'cbba')")
    ranking = table1_claims(base, paper)[8]
    assert ranking.holds is True and "`auction` 1.00, `milp-lkh3` 2.00, `cbba` 3.00" in ranking.evidence
    better_cbba = base.copy()
    better_cbba.loc[better_cbba["solver"] == "cbba", "dist_km_mean"] = 12.9
    assert table1_claims(better_cbba, paper)[8].holds is False
