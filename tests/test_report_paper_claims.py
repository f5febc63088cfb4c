"""The report's claims section: every pairwise claim of the paper's Tables I–III and ManiSkill
figure, judged on the records by the headline's rule (reproduces / not detected / reversed /
too few seeds / not measured), the sensitivity statements with whether they were run, and a
summary per claim group."""

from __future__ import annotations

import pytest

from harness.report.build import ReportOptions, build_report
from harness.report.paper_claims import VERDICTS, paper_claims
from harness.report.paper_values import DEFAULT_FILE, load_paper_values
from tests.test_report_helpers import selection_rows, write_run

REPS = 200


def _rows(markdown: str) -> dict[str, list[str]]:
    """A rendered table's rows by their first cell."""
    rows = {}
    for line in markdown.splitlines():
        if line.startswith("| ") and not line.startswith(("| Claim", "| Claims of")):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    return rows


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    """nut_assembly: e2dt far above dt (5 seeds each), far below quality-only (5 seeds), one
    diversity-only seed; e2dt's windows less redundant than dt's; relo on rotate_valve only for
    ManiSkill's stand-in; one e2dt eta sweep trial."""
    results = tmp_path_factory.mktemp("claims")
    for seed in range(5):
        write_run(results, "e2dt", "nut_assembly", seed, (0.3, 0.5, 0.8 + 0.02 * seed), selection=selection_rows([0.05, 0.05], [0.4, 0.4]), config={"H": 10})
        write_run(results, "dt", "nut_assembly", seed, (0.1, 0.1, 0.1 + 0.02 * seed), selection=selection_rows([0.6, 0.6], [0.05, 0.05]))
        write_run(results, "e2dt-quality-only", "nut_assembly", seed, (0.5, 0.9, 0.95 + 0.01 * seed), selection=selection_rows([0.7, 0.7], [0.06, 0.06]))
        for method in ("e2dt", "dt"):
            write_run(results, method, "rotate_valve", seed, (0.2, 0.3, 0.4 + 0.01 * seed))
    write_run(results, "e2dt-diversity-only", "nut_assembly", 0, (0.0, 0.1, 0.2))
    # the sweep: eta flat inside [0.6, 0.8], k/N far apart inside [0.08, 0.20], H run, K not
    for seed, (eta_06, eta_08, k_01, k_02) in enumerate(((0.50, 0.55, 0.80, 0.10), (0.60, 0.52, 0.82, 0.12))):
        write_run(results, "e2dt", "nut_assembly", 10 + seed, (0.0, 0.1, eta_06), overrides={"eta": 0.6})
        write_run(results, "e2dt", "nut_assembly", 10 + seed, (0.0, 0.1, eta_08), overrides={"eta": 0.8})
        write_run(results, "e2dt", "nut_assembly", 10 + seed, (0.0, 0.1, k_01), overrides={"k_over_n": 0.1})
        write_run(results, "e2dt", "nut_assembly", 10 + seed, (0.0, 0.1, k_02), overrides={"k_over_n": 0.2})
        write_run(results, "e2dt", "nut_assembly", 10 + seed, (0.0, 0.1, 0.3), overrides={"H": 20}, selection=selection_rows([0.1, 0.1], [0.2 + 0.01 * seed] * 2))
    return results


@pytest.fixture(scope="module")
def report(records, tmp_path_factory):
    return build_report(ReportOptions(results=records, out=tmp_path_factory.mktemp("out"), reps=REPS, compare_paper=True))


def test_each_claim_gets_the_verdict_its_records_support(report):
    rows = _rows(report.files["tables/paper_claims.md"].decode())
    # columns: paper, ours, seeds, P, MDE, verdict
    e2dt_dt = rows["Table I — NutAsm: E²DT > DT (success %)"]
    assert e2dt_dt[0] == "55.6 vs 31.7" and e2dt_dt[2] == "5 / 5" and e2dt_dt[5] == "**reproduces**"
    assert float(e2dt_dt[3].split()[0]) == 1.0 and float(e2dt_dt[4]) > 0  # every e2dt seed above every dt seed; an MDE
    assert rows["Table III — NutAsm: E²DT > E²DT Quality-Only (success %)"][5] == "**reversed**"
    assert rows["Table III — NutAsm: E²DT > E²DT Diversity-Only (success %)"][5] == "**too few seeds**"
    assert rows["Table I — NutAsm: E²DT > SynthER (success %)"][5] == "**not measured**"
    assert rows["Table I — BlockStack: E²DT > DT (success %)"][2] == "0 / 0"
    # lower is better: E²DT's windows are less redundant than DT's, so "E²DT < DT (redundancy %)" holds
    redundancy = rows["Table III — NutAsm: E²DT < DT (redundancy %)"]
    assert redundancy[0] == "10.1 vs 42.3" and redundancy[5] == "**reproduces**"
    assert rows["Table III — NutAsm: E²DT > E²DT Quality-Only (diversity)"][5] == "**reproduces**"


def test_a_claim_against_dt_says_what_the_headline_says(report):
    claims = _rows(report.files["tables/paper_claims.md"].decode())["Table I — NutAsm: E²DT > DT (success %)"]
    headline = _rows(report.files["tables/headline_e2dt_vs_dt.md"].decode())["NutAsm — E²DT"]
    assert claims[3] == headline[3]  # the same P(E²DT > DT) [CI], by the same bootstrap


def test_a_maniskill_claim_moves_to_its_stand_in_when_only_that_has_runs(report):
    rows = _rows(report.files["tables/paper_claims.md"].decode())
    assert rows["ManiSkill figure — TurnFaucet (on rotate_valve): E²DT > DT (success %)"][2] == "5 / 5"
    assert rows["ManiSkill figure — PickYCB: E²DT > DT (success %)"][5] == "**not measured**"  # no peg_insertion runs either
    header = report.files["tables/maniskill_success.md"].decode().splitlines()[2]
    # the stand-in takes its paper task's column when only it has runs; with neither run, both stay
    assert "RotateValve (for TurnFaucet)" in header and "| TurnFaucet |" not in header
    assert "| PickYCB | PegInsertion (for PickYCB) |" in header


def test_sensitivity_statements_are_judged_on_the_sweep_points_inside_their_ranges(report):
    rows = _rows(report.files["tables/paper_claims.md"].decode())
    eta = rows["Sensitivity: performance remains stable for η in [0.6, 0.8]"]
    assert eta[1:3] == ["0.6: 55.0, 0.8: 53.5", "2 / 2"] and eta[5] == "**holds**"
    k = rows["Sensitivity: performance remains stable for k/N in [0.08, 0.20]"]
    assert k[5] == "**does not hold: 0.1 and 0.2 differ, P(0.2 better) = 0.00 [0.00, 0.00]**"
    # H: the sweep's H = 20 runs against the default-variant runs at e2dt's default H (their selection diversity 0.4)
    h = rows["Sensitivity: a larger H improves temporal consistency but may reduce the candidate pool's diversity"]
    assert h[5].startswith("**holds in part: the selection's diversity falls with H (0.400 at H = ") and "0.205 at 20, P(H = " in h[5]
    assert h[5].endswith("more diverse) = 1.00 [1.00, 1.00]); temporal consistency is not measured**")
    assert rows["Sensitivity: K in [5k, 15k] balances computation against buffer-drift tracking"][5] == "**not run**"


def test_a_stability_statement_needs_two_values_in_its_range(records, tmp_path):
    from harness.report.paper_claims import judge_statement

    assert judge_statement("eta", "stable", {0.5: [10.0, 20.0], 0.7: [15.0, 12.0], 0.9: [30.0, 31.0]}, REPS).verdict == "cannot be judged: 1 swept value(s) in [0.6, 0.8], stability needs two"
    assert judge_statement("eta", "stable", {0.6: [10.0], 0.8: [15.0, 12.0]}, REPS).verdict == "too few seeds"
    assert judge_statement("eta", "stable", None, REPS).verdict == "not run"


def test_h_is_judged_on_the_selections_diversity_and_k_as_a_stability_range_about_its_default():
    from harness.report.paper_claims import judge_statement, statement_column

    success = {5.0: [10.0, 12.0, 11.0], 10.0: [12.0, 13.0, 11.0], 20.0: [9.0, 10.0, 12.0]}
    falls = judge_statement("H", "h", success, REPS, {5.0: [0.50, 0.52, 0.51], 10.0: [0.40, 0.41, 0.42], 20.0: [0.30, 0.31, 0.29]})
    assert falls.verdict == "holds in part: the selection's diversity falls with H (0.510 at H = 5, 0.300 at 20, P(H = 5 more diverse) = 1.00 [1.00, 1.00]); temporal consistency is not measured"
    assert statement_column(falls.verdict) == "not measured"  # half of the statement is not measured
    rises = judge_statement("H", "h", success, REPS, {5.0: [0.30, 0.31], 20.0: [0.50, 0.52]})
    assert rises.verdict.startswith("does not hold: the selection's diversity rises with H") and statement_column(rises.verdict) == "reversed"
    mixed = judge_statement("H", "h", success, REPS, {5.0: [0.30, 0.50], 20.0: [0.31, 0.49]})
    assert mixed.verdict.startswith("not detected: the selection's diversity (0.400 at H = 5, 0.400 at 20") and statement_column(mixed.verdict) == "not detected"
    assert judge_statement("H", "h", success, REPS, {20.0: [0.3, 0.3]}).verdict.startswith("cannot be judged: diversity at 1 swept value(s) of H")
    assert judge_statement("H", "h", success, REPS, {5.0: [0.3], 20.0: [0.5, 0.4]}).verdict == "too few seeds"
    # K at 300 / 600 / 1200 updates with the default 600: [300, 900] holds 300 and 600; 1200 lies outside
    k_runs = {300.0: [10.0, 12.0, 11.0], 600.0: [11.0, 12.0, 10.0], 1200.0: [40.0, 42.0, 41.0]}
    stable = judge_statement("K", "k", k_runs, REPS, default=600.0)
    assert stable.verdict == "holds in part: success stable for K in [300, 900] (0.5–1.5 × the default 600); buffer-drift tracking is not measured"
    assert sorted(stable.runs_at) == [300.0, 600.0] and statement_column(stable.verdict) == "not measured"
    apart = judge_statement("K", "k", k_runs, REPS, default=1000.0)  # [500, 1500]: 600 and 1200
    assert apart.verdict == "does not hold: 600 and 1200 differ, P(1200 better) = 1.00 [1.00, 1.00]"
    assert judge_statement("K", "k", k_runs, REPS).verdict == "cannot be judged: the records' runs hold no default K"


def test_the_summary_counts_every_claim_once(report):
    summary = _rows(report.files["tables/paper_claims_summary.md"].decode())
    claims = paper_claims(load_paper_values(DEFAULT_FILE))
    pairwise = {k: v for k, v in summary.items() if k != "Sensitivity statements"}
    assert sum(int(v[0]) for v in pairwise.values()) == len(claims)
    for counts in pairwise.values():
        assert int(counts[0]) == sum(int(c) for c in counts[1 : 1 + len(VERDICTS)])
    assert summary["Table I — NutAsm"][:6] == ["6", "1", "0", "0", "0", "5"]  # vs DT reproduces; no baseline has runs
    assert summary["Table III — NutAsm"][:6] == ["5", "3", "0", "1", "1", "0"]
    assert summary["Sensitivity statements"][:6] == ["4", "1", "0", "1", "0", "2"]  # eta holds, k/N does not, H holds in part, K not run


def test_without_compare_paper_there_is_no_claims_section(records, tmp_path):
    report = build_report(ReportOptions(results=records, out=tmp_path / "out", reps=REPS))
    assert "tables/paper_claims.md" not in report.files and "tables/paper_claims_summary.md" not in report.files


def test_a_report_of_e2dt_alone_still_judges_the_sensitivity_statements(records, tmp_path):
    # no pairwise claim has both sides among --methods e2dt; the sweep's statements are e2dt's own
    alone = build_report(ReportOptions(results=records, out=tmp_path, reps=REPS, compare_paper=True, methods=["e2dt"], tasks=["nut_assembly"]))
    rows = _rows(alone.files["tables/paper_claims.md"].decode())
    assert rows["Sensitivity: performance remains stable for η in [0.6, 0.8]"][5] == "**holds**"
    assert not any(claim.startswith("Table") for claim in rows)
