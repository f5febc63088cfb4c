"""The report's headline (E²DT vs DT per task), `--variants` rows, `harness export`, the
context line of `harness run`, and the committed reference benchmark's byte-identical re-render."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from harness.records.export import RECORD_FILES, export_records
from harness.report.build import ReportOptions, build_report
from harness.report.headline import verdict
from harness.report.layout import method_label, method_order
from harness.report.reference_context import context_line
from harness.report.statistics import Estimate
from tests.test_report_helpers import write_run

REPO = Path(__file__).resolve().parent.parent


def _headline_rows(report) -> dict[tuple[str, str, str], dict]:
    return {(r["task"], r["method"], r["metric"]): r for r in report.rows if r["item"] == "headline"}


def test_headline_says_e2dt_beats_dt_only_when_the_ci_of_p_excludes_one_half(tmp_path):
    for seed in range(5):
        write_run(tmp_path, "e2dt", "nut_assembly", seed, (0.0, 0.6, 0.8 + 0.02 * seed))
        write_run(tmp_path, "dt", "nut_assembly", seed, (0.0, 0.2, 0.2 + 0.02 * seed))
        write_run(tmp_path, "e2dt", "door_open", seed, (0.0, 0.5, 0.5))
        write_run(tmp_path, "dt", "door_open", seed, (0.0, 0.5, 0.5))
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=200))
    rows = _headline_rows(report)
    p = rows[("nut_assembly", "e2dt", "probability_of_improvement")]
    assert p["value"] == 1.0 and p["ci_low"] > 0.5
    diff = rows[("nut_assembly", "e2dt", "iqm_difference")]
    assert diff["value"] == pytest.approx(0.6) and diff["ci_low"] > 0
    assert rows[("door_open", "e2dt", "probability_of_improvement")]["value"] == 0.5
    table = report.files["tables/headline_e2dt_vs_dt.md"].decode()
    assert "E²DT beats DT" in table and "no detectable difference" in table
    index = report.files["index.md"].decode()
    assert index.index("## Headline: does E²DT beat DT?") < index.index("## The paper's tables")
    # beside it (harness/report/detectable.py): what the records could detect, the secondary measures
    assert index.index("E²DT vs DT per task") < index.index("what these records could detect") < index.index("secondary measures beside success") < index.index("## The paper's tables")


def test_verdict_reads_the_ci_of_p():
    assert verdict(Estimate(0.8, 0.6, 0.95, 5)) == "E²DT beats DT"
    assert verdict(Estimate(0.2, 0.05, 0.4, 5)) == "DT beats E²DT"
    assert verdict(Estimate(0.6, 0.3, 0.9, 5)) == "no detectable difference"
    assert verdict(Estimate(1.0, float("nan"), float("nan"), 1)).startswith("no detectable difference")


def test_variants_become_rows_of_their_own_only_when_asked(tmp_path):
    for seed in range(3):
        write_run(tmp_path, "e2dt", "nut_assembly", seed, (0.0, 0.2, 0.3))
        write_run(tmp_path, "e2dt", "nut_assembly", seed, (0.0, 0.4, 0.5), overrides={"is_exponent": 0.0})
        write_run(tmp_path, "dt", "nut_assembly", seed, (0.0, 0.2, 0.2))
    plain = build_report(ReportOptions(results=tmp_path, out=tmp_path / "a", reps=100))
    assert {m for (_, m, _) in _headline_rows(plain)} == {"e2dt", "dt"}  # dt: its own online gain
    both = build_report(ReportOptions(results=tmp_path, out=tmp_path / "b", reps=100, variants=True))
    assert {m for (_, m, _) in _headline_rows(both)} == {"e2dt", "e2dt[is_exponent=0.0]", "dt"}
    table3 = both.files["tables/table3_ablation_nut_assembly.md"].decode()
    assert "E²DT (Full) (is_exponent=0.0)" in table3
    assert method_order({"dt", "e2dt[is_exponent=0.0]", "e2dt", "relo"}) == ["dt", "relo", "e2dt", "e2dt[is_exponent=0.0]"]
    assert method_label("e2dt[is_exponent=0.0]") == "E²DT (is_exponent=0.0)"


def test_export_copies_the_small_records_of_finished_runs_only(tmp_path):
    done = write_run(tmp_path / "results", "dt", "lift", 0, (0.0, 0.5, 1.0))
    (done.path / "checkpoints").mkdir()
    (done.path / "checkpoints" / "last.pt").write_bytes(b"x")
    (done.path / "log.txt").write_text("log")
    write_run(tmp_path / "results", "dt", "lift", 1, (0.0, 0.5, 1.0), state="running")
    copied = export_records(tmp_path / "results", tmp_path / "ref")
    assert copied == ["quick/lift/dt/default/seed0"]
    files = sorted(p.name for p in (tmp_path / "ref" / copied[0]).iterdir())
    assert set(files) <= set(RECORD_FILES) and "summary.json" in files and "spec.json" in files
    # the export renders the same report as the original records
    a = build_report(ReportOptions(results=tmp_path / "results", out=tmp_path / "o1", reps=50))
    b = build_report(ReportOptions(results=tmp_path / "ref", out=tmp_path / "o2", reps=50))
    assert a.files["results.csv"] == b.files["results.csv"]


def test_context_line_names_the_reference_and_the_paper(tmp_path):
    results = tmp_path / "results.csv"
    with results.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["item", "task", "method", "versus", "metric", "x", "value", "ci_low", "ci_high", "n_seeds"])
        writer.writerow(["table1_robosuite", "nut_assembly", "e2dt", "", "success_pct", "", "40.0", "30.0", "50.0", "5"])
    (tmp_path / "index.md").write_text("# report\n\n- **budget**: `medium`\n")
    paper = tmp_path / "paper_values.yaml"
    paper.write_text("values:\n  - {table: tab:sim_robosuite, row: E2DT, column: NutAsm, method: e2dt, task: nut_assembly, metric: success_pct, mean: 48.2, ci: 2.5}\n")
    line = context_line("e2dt", "nut_assembly", "quick", 0.1, results, paper)
    assert line == (
        "e2dt on nut_assembly (quick): final success_once 0.10; reference benchmark 0.40 ± 0.10 over 5 seeds "
        "(budget medium, not this run's quick; reports/reference/); paper 0.48 ± 0.03 (budget not stated by the paper)"
    )
    assert "no reference benchmark cell" in context_line("relo", "lift", "medium", 0.5, results, paper)


# The committed reports and the `harness report` options their READMEs give (reports/<name>/README.md),
# run from the repository root (the index page names the --results folder as given).
COMMITTED_REPORTS = {
    "reference": {"compare_paper": True, "variants": True},
    "reference-2026-12-15": {"compare_paper": True, "variants": True},  # v1, frozen (its README)
    "sim_twin": {"budget": "quick", "methods": ["bc", "dt", "e2dt"], "compare_paper": True, "expected_seeds": 3},
    "baselines": {"methods": ["skilltree", "dt", "maple", "synther", "sac"], "variants": True, "expected_seeds": 3},
    "baselines/maple_reward_scale_1": {"variants": True, "expected_seeds": 3},
    "credibility": {"budget": "credibility", "tasks": ["lift"], "expected_seeds": 1, "reference_curves": Path("reports/credibility/reference_curves.yaml"), "variants": True},
    "maniskill": {"methods": ["dt", "e2dt"], "tasks": ["pick_cube", "stack_cube", "peg_insertion", "rotate_valve"], "compare_paper": True, "expected_seeds": 5},
    "sensitivity": {"methods": ["e2dt"], "tasks": ["nut_assembly"], "variants": True, "compare_paper": True, "expected_seeds": 3},
}


@pytest.mark.parametrize("name", sorted(COMMITTED_REPORTS))
def test_the_committed_reports_rerender_byte_identically(monkeypatch, name):
    folder = REPO / "reports" / name
    assert (folder / "records").is_dir(), f"the {name} report's records are committed under reports/{name}/records"
    assert (folder / "README.md").is_file()
    monkeypatch.chdir(REPO)
    verdicts = REPO / "reports" / "credibility" / "verdicts.yaml"  # what `harness report` reads by default in the checkout
    options = ReportOptions(results=Path(f"reports/{name}/records"), out=Path(f"reports/{name}"), learning_verdicts=verdicts, **COMMITTED_REPORTS[name])
    report = build_report(options)
    for relative, data in sorted(report.files.items()):
        assert (folder / relative).read_bytes() == data, f"reports/{name}/{relative} differs from a fresh render"
