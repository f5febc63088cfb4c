"""`harness report` over synthetic run records with known answers: table cells, flags, missing
cells, Table III diagnostics, --compare-paper, LaTeX sanity, results.csv."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest
from rliable import library as rly
from rliable import metrics

from harness.report.build import ReportOptions, build_report
from harness.report.statistics import BOOTSTRAP_SEED
from tests.test_report_helpers import selection_rows, write_run

REPS = 200
E2DT_BLOCK = [0.6, 0.7, 0.8, 0.9, 1.0]
DT_BLOCK = [0.2, 0.4, 0.4, 0.5, 0.3]
HER_BLOCK = [0.1, 0.3, 0.2]  # 3 of 5 seeds: flagged
E2DT_NUT = [0.5, 0.6, 0.5, 0.7, 0.6]
DT_NUT = [0.3, 0.3, 0.3, 0.3, 0.3]  # identical seeds: CI of width 0
QO_NUT = [0.45]  # a single seed: no CI
E2DT_REDUNDANCY = [[0.1, 0.3], [0.2, 0.2], [0.1, 0.1], [0.3, 0.1], [0.2, 0.4]]  # per seed, online rows
E2DT_DIVERSITY = [[0.8, 0.9], [0.7, 0.9], [0.8, 0.8], [0.9, 0.9], [0.6, 0.8]]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    root = tmp_path_factory.mktemp("report") / "results"
    for seed, final in enumerate(E2DT_BLOCK):
        write_run(root, "e2dt", "block_stack", seed, (0.1, final / 2, final))
    for seed, final in enumerate(DT_BLOCK):
        write_run(root, "dt", "block_stack", seed, (0.0, final / 2, final))
    for seed, final in enumerate(HER_BLOCK):
        write_run(root, "her", "block_stack", seed, (0.0, final, final))
    for seed, final in enumerate(E2DT_NUT):
        write_run(root, "e2dt", "nut_assembly", seed, (0.2, 0.4, final), selection=selection_rows(E2DT_REDUNDANCY[seed], E2DT_DIVERSITY[seed]))
    for seed, final in enumerate(DT_NUT):
        write_run(root, "dt", "nut_assembly", seed, (0.1, 0.2, final), selection=selection_rows([0.5, 0.5], [0.4, 0.4]))
    write_run(root, "e2dt-quality-only", "nut_assembly", 0, (0.1, 0.3, QO_NUT[0]))  # no selection.csv
    write_run(root, "bc", "block_stack", 0, (0.0, 0.1, 0.2))  # an extra method
    write_run(root, "e2dt", "block_stack", 7, (0.1, 0.2, 0.3), state="failed")  # not finished: ignored
    broken = write_run(root, "sac", "block_stack", 0, (0.1, 0.2, 0.3))  # finished, but its eval.csv is gone
    broken.csv("eval").unlink()
    return root


@pytest.fixture(scope="module")
def report(results, tmp_path_factory):
    return build_report(ReportOptions(results=results, out=tmp_path_factory.mktemp("out"), reps=REPS))


@pytest.fixture(scope="module")
def compared(results, tmp_path_factory):
    return build_report(ReportOptions(results=results, out=tmp_path_factory.mktemp("out_cmp"), reps=REPS, compare_paper=True, tasks=["block_stack", "nut_assembly"]))


def _md_rows(report, key):
    text = report.files[f"tables/{key}.md"].decode()
    rows = {}
    header = None
    for line in text.splitlines():
        if line.startswith("| ") and header is None:
            header = [c.strip() for c in line.strip("|").split("|")]
        elif line.startswith("| "):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = dict(zip(header[1:], cells[1:], strict=True))
    return rows


def _ci_text(values, decimals=1, factor=100.0):
    scores = np.asarray(values, dtype=float).reshape(-1, 1) * factor
    np.random.seed(BOOTSTRAP_SEED)
    point, ci = rly.get_interval_estimates({"m": scores}, lambda s: np.array([metrics.aggregate_mean(s)]), reps=REPS)
    low, high = ci["m"][0, 0], ci["m"][1, 0]
    return f"{np.mean(values) * factor:.{decimals}f} [{low:.{decimals}f}, {high:.{decimals}f}]"


def test_table1_cells_equal_hand_computed_means_and_rliable_cis(report):
    rows = _md_rows(report, "table1_robosuite")
    assert rows["E²DT"]["BlockStack"] == f"**{_ci_text(E2DT_BLOCK)}**"  # the best: bold
    assert rows["DT"]["BlockStack"] == _ci_text(DT_BLOCK)
    assert rows["E²DT"]["BlockStack"].startswith("**80.0 [")
    assert rows["DT"]["NutAsm"] == "30.0 [30.0, 30.0]"  # identical seeds
    assert rows["E²DT"]["NutAsm"] == f"**{_ci_text(E2DT_NUT)}**"


def test_same_rows_and_columns_as_the_paper_plus_extras(report):
    text = report.files["tables/table1_robosuite.md"].decode()
    header = text.splitlines()[2]
    assert header == "| Method | BlockStack | NutAsm | DoorOpen | PickPlace |"
    labels = list(_md_rows(report, "table1_robosuite"))
    assert labels[:7] == ["DT", "HER", "SynthER", "MAPLE", "ReLo", "SkillTree", "E²DT"]
    assert "BC" in labels[7:] and "E²DT Quality-Only" in labels[7:]
    assert list(_md_rows(report, "table2_real_robot")["DT"]) == ["High-Shelf (sim twin)", "Stacking (sim twin)", "Target Grasp (sim twin)"]
    assert "sim twin" in report.files["tables/table2_real_robot.md"].decode().splitlines()[0]
    assert list(_md_rows(report, "table2_real_robot_arm")["DT"]) == ["High-Shelf", "Stacking", "Target Grasp"]  # the real arm's rows, apart


def test_missing_cells_are_dashes_with_a_footnote(report):
    rows = _md_rows(report, "table1_robosuite")
    assert rows["SynthER"] == {"BlockStack": "—", "NutAsm": "—", "DoorOpen": "—", "PickPlace": "—"}
    assert rows["E²DT"]["DoorOpen"] == "—"
    text = report.files["tables/table1_robosuite.md"].decode()
    assert "—: no finished runs for this cell; nothing is filled in." in text
    assert all(v == "—" for row in _md_rows(report, "table2_real_robot").values() for v in row.values())


def test_cells_with_fewer_seeds_are_flagged(report):
    rows = _md_rows(report, "table1_robosuite")
    assert rows["HER"]["BlockStack"] == _ci_text(HER_BLOCK) + " [n=3/5]"
    assert rows["BC"]["BlockStack"] == "20.0 [n=1/5]"  # one seed: no interval, flagged
    text = report.files["tables/table1_robosuite.md"].decode()
    assert "[n=3/5]: only 3 of the expected 5 seeds finished" in text
    assert "[n=1/5]" in text and "A cell of a single seed has no [low, high]" in text
    tex = report.files["tables/table1_robosuite.tex"].decode()
    assert r"\textsuperscript{n=3/5}" in tex


def test_table3_diagnostics_are_means_over_online_refresh_rows(report):
    rows = _md_rows(report, "table3_ablation_nut_assembly")
    assert list(rows) == ["E²DT (Full)", "Quality-Only", "Diversity-Only", "Uniform Replay"]
    per_run_redundancy = [np.mean(r) for r in E2DT_REDUNDANCY]  # the offline row (0.9) is not counted
    per_run_diversity = [np.mean(d) for d in E2DT_DIVERSITY]
    full = rows["E²DT (Full)"]
    assert full["Success % ↑"] == f"**{_ci_text(E2DT_NUT)}**"
    assert full["Redund. % ↓"] == f"**{_ci_text(per_run_redundancy)}**"  # lower is better: bold
    assert full["Diversity ↑"] == f"**{_ci_text(per_run_diversity, decimals=2, factor=1.0)}**"
    uniform = rows["Uniform Replay"]
    assert uniform == {"Success % ↑": "30.0 [30.0, 30.0]", "Redund. % ↓": "50.0 [50.0, 50.0]", "Diversity ↑": "0.40 [0.40, 0.40]"}
    quality_only = rows["Quality-Only"]
    assert quality_only == {"Success % ↑": "45.0 [n=1/5]", "Redund. % ↓": "—", "Diversity ↑": "—"}
    assert rows["Diversity-Only"] == {"Success % ↑": "—", "Redund. % ↓": "—", "Diversity ↑": "—"}
    text = report.files["tables/table3_ablation_nut_assembly.md"].decode()
    assert "Uniform Replay is the `dt` method" in text and "online-phase refresh rows" in text


def test_compare_paper_adds_paper_value_and_difference(compared):
    rows = _md_rows(compared, "table1_robosuite")
    assert list(rows["DT"]) == ["BlockStack", "BlockStack paper ±", "BlockStack Δ", "NutAsm", "NutAsm paper ±", "NutAsm Δ"]
    assert rows["DT"]["BlockStack paper ±"] == "60.1 ± 3.3"  # the paper's own form
    assert rows["DT"]["BlockStack Δ"] == f"{np.mean(DT_BLOCK) * 100 - 60.1:+.1f}"
    assert rows["E²DT"]["NutAsm paper ±"] == "55.6 ± 2.3" and rows["E²DT"]["NutAsm Δ"] == f"{np.mean(E2DT_NUT) * 100 - 55.6:+.1f}"
    assert rows["SynthER"]["BlockStack"] == "—" and rows["SynthER"]["BlockStack paper ±"] == "67.2 ± 3.2" and rows["SynthER"]["BlockStack Δ"] == "—"
    assert rows["BC"]["BlockStack paper ±"] == "—"  # not in the paper
    ablation = _md_rows(compared, "table3_ablation_nut_assembly")
    assert ablation["Uniform Replay"]["Success % ↑ paper ±"] == "31.2 ± 3.4"
    assert ablation["E²DT (Full)"]["Diversity ↑ paper ±"] == "0.87 ± 0.03"
    tex = compared.files["tables/table1_robosuite.tex"].decode()
    assert r"\multicolumn{3}{c}{\textbf{BlockStack}}" in tex and r"\cmidrule(lr){2-4}" in tex
    rows_csv = list(csv.DictReader(compared.files["results.csv"].decode().splitlines()))
    paper_rows = [r for r in rows_csv if r["metric"] == "success_pct_paper" and r["method"] == "dt" and r["task"] == "block_stack"]
    assert paper_rows and float(paper_rows[0]["value"]) == 60.1
    assert "tables/table2_real_robot.md" not in compared.files  # --tasks left no Table II column


def _latex_sane(tex: str) -> None:
    stack = []
    for kind, name in re.findall(r"\\(begin|end)\{(\w+)\}", tex):
        if kind == "begin":
            stack.append(name)
        else:
            assert stack and stack.pop() == name, f"unbalanced \\end{{{name}}}"
    assert not stack, f"unclosed {stack}"
    body = "\n".join(line for line in tex.splitlines() if not line.startswith("%"))
    text = re.sub(r"\\label\{[^}]*\}", "", body)  # a label may hold _
    for char in ("%", "_", "#"):
        assert not re.search(rf"(?<!\\){re.escape(char)}", text), f"unescaped {char}"
    depth = 0
    for ch in re.sub(r"\\[{}]", "", body):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        assert depth >= 0
    assert depth == 0, "unbalanced braces"
    assert "\\toprule" in tex and "\\midrule" in tex and "\\bottomrule" in tex
    columns = len(re.search(r"\\begin\{tabular\}\{(\w+)\}", tex).group(1))
    for line in body.split("\\midrule")[1].split("\\bottomrule")[0].strip().splitlines():
        assert line.endswith("\\\\") and len(re.split(r"(?<!\\)&", line)) == columns, line


def test_latex_tables_are_sane(report, compared):
    for rep in (report, compared):
        for name, data in rep.files.items():
            if name.endswith(".tex"):
                _latex_sane(data.decode())
    from harness.report.tables import escape_latex

    assert escape_latex("a_b & 50% #1 {x} ~ ^ \\") == r"a\_b \& 50\% \#1 \{x\} \textasciitilde{} \textasciicircum{} \textbackslash{}"


def test_results_csv_holds_every_number_with_cis(report):
    rows = list(csv.DictReader(report.files["results.csv"].decode().splitlines()))
    assert list(rows[0]) == ["item", "task", "method", "versus", "metric", "x", "value", "ci_low", "ci_high", "n_seeds"]
    cell = next(r for r in rows if r["item"] == "table1_robosuite" and r["method"] == "e2dt" and r["task"] == "block_stack")
    assert float(cell["value"]) == pytest.approx(80.0) and cell["n_seeds"] == "5"
    np.random.seed(BOOTSTRAP_SEED)
    _, ci = rly.get_interval_estimates({"m": np.array(E2DT_BLOCK).reshape(-1, 1) * 100}, lambda s: np.array([metrics.aggregate_mean(s)]), reps=REPS)
    assert (float(cell["ci_low"]), float(cell["ci_high"])) == pytest.approx((ci["m"][0, 0], ci["m"][1, 0]), abs=1e-6)
    missing = next(r for r in rows if r["item"] == "table1_robosuite" and r["method"] == "synther" and r["task"] == "block_stack")
    assert missing["value"] == "" and missing["n_seeds"] == "0"
    items = {r["item"] for r in rows}
    assert {
        "table1_robosuite",
        "table3_ablation_nut_assembly",
        "aggregates_robosuite",
        "performance_profile_robosuite",
        "probability_of_improvement",
        "sample_efficiency_robosuite",
        "steps_to_threshold",
    } <= items
    curve = [r for r in rows if r["item"] == "sample_efficiency_robosuite" and r["method"] == "e2dt" and r["task"] == "block_stack"]
    assert [int(r["x"]) for r in curve] == [0, 1500, 3000]
    assert float(curve[-1]["value"]) == pytest.approx(metrics.aggregate_iqm(np.array(E2DT_BLOCK).reshape(-1, 1)) * 100)


def test_aggregates_and_probability_of_improvement_match_rliable(report):
    rows = list(csv.DictReader(report.files["results.csv"].decode().splitlines()))
    # RoboSuite group: block_stack and nut_assembly have runs; e2dt and dt ran both (seeds 0-4)
    matrix = np.column_stack([E2DT_BLOCK, E2DT_NUT]) * 100
    agg = next(r for r in rows if r["item"] == "aggregates_robosuite" and r["method"] == "e2dt" and r["metric"] == "iqm_success_pct" and r["task"] == "aggregate:robosuite")
    np.random.seed(BOOTSTRAP_SEED)
    point, ci = rly.get_interval_estimates({"m": matrix}, lambda s: np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)]), reps=REPS)
    assert float(agg["value"]) == pytest.approx(point["m"][0]) and float(agg["ci_low"]) == pytest.approx(ci["m"][0, 0]) and float(agg["ci_high"]) == pytest.approx(ci["m"][1, 0])
    poi = next(r for r in rows if r["item"] == "probability_of_improvement" and r["versus"] == "dt")
    x, y = np.column_stack([E2DT_BLOCK, E2DT_NUT]), np.column_stack([DT_BLOCK, DT_NUT])
    np.random.seed(BOOTSTRAP_SEED)
    points, intervals = rly.get_interval_estimates({"p": [x, y]}, metrics.probability_of_improvement, reps=REPS)
    assert float(poi["value"]) == pytest.approx(points["p"]) and float(poi["ci_low"]) == pytest.approx(np.ravel(intervals["p"])[0])
    text = report.files["tables/aggregates_robosuite.md"].decode()
    assert "HER is not aggregated: no runs on nut_assembly." in text


def test_steps_to_threshold_table(report):
    rows = _md_rows(report, "steps_to_threshold")
    # e2dt block_stack: curves (0.1, f/2, f); f/2 >= 0.5 only for f = 1.0 -> 1500; others reach at 3000
    assert rows["E²DT"]["BlockStack"] == "3,000 (5/5)"
    assert rows["DT"]["BlockStack"] == "not reached (1/5)"  # only the seed ending at 0.5 reaches 50%
    assert rows["E²DT"]["NutAsm"] == "3,000 (5/5)"


def test_unfinished_runs_are_ignored_and_unreadable_ones_listed(report):
    rows = _md_rows(report, "table1_robosuite")
    assert "SAC" not in rows  # its only run is unreadable
    assert rows["E²DT"]["BlockStack"].startswith("**80.0 [")  # the failed seed 7 is not averaged in
    index = report.files["index.md"].decode()
    assert "1 unreadable record(s) skipped" in index and "quick/block_stack/sac/default/seed0: eval.csv is missing" in index


def test_an_asymmetric_interval_is_printed_as_itself_and_the_paper_keeps_its_plus_minus():
    from harness.report.statistics import Estimate
    from harness.report.tables import Column, Row, Table, render_latex, render_markdown

    # BC on 3 seeds with successes 0, 0.5, 0.5: the mean 33.3 sits high in its interval [0, 50]
    table = Table(
        "t", "T", "Method", [Column("lift", "Lift", "Lift")], [Row("bc", "BC", "BC")], {("bc", "lift"): Estimate(100 / 3, 0.0, 50.0, 3)}, paper={("bc", "lift"): (40.0, 2.5)}
    )
    md, tex = render_markdown(table), render_latex(table)
    assert "| BC | **33.3 [0.0, 50.0]** | 40.0 ± 2.5 | -6.7 |" in md or "| BC | 33.3 [0.0, 50.0] | 40.0 ± 2.5 | -6.7 |" in md
    assert "| Method | Lift | Lift paper ± | Lift Δ |" in md and "±" not in md.split("\n")[4].split("|")[2]
    assert "33.3 [0.0, 50.0] & 40.0 $\\pm$ 2.5 & $-6.7$" in tex and r"paper $\pm$" in tex


def test_table_two_sim_twin_rows_are_labelled_and_kept_apart_from_the_real_arm(tmp_path):
    root = tmp_path / "results"
    for seed, final in enumerate((0.4, 0.5, 0.6)):
        write_run(root, "dt", "target_grasp", seed, (0.0, final / 2, final))
    write_run(root, "dt", "target_grasp_real", 0, (0.0, 0.1, 0.2))
    report = build_report(ReportOptions(results=root, out=tmp_path / "out", reps=REPS, compare_paper=True, tasks=["target_grasp", "target_grasp_real"]))
    twin_text = report.files["tables/table2_real_robot.md"].decode()
    assert "sim twin" in twin_text.splitlines()[0]
    twin = _md_rows(report, "table2_real_robot")
    assert list(twin["DT"]) == ["Target Grasp (sim twin)", "Target Grasp (sim twin) paper ±", "Target Grasp (sim twin) Δ"]
    assert twin["DT"]["Target Grasp (sim twin)"].startswith("50.0 [") and twin["DT"]["Target Grasp (sim twin) paper ±"] == "54.7 ± 3.6"
    real = _md_rows(report, "table2_real_robot_arm")
    assert real["DT"]["Target Grasp"].startswith("20.0") and real["DT"]["Target Grasp paper ±"] == "54.7 ± 3.6"
    assert "sim twin" not in report.files["tables/table2_real_robot_arm.md"].decode()
