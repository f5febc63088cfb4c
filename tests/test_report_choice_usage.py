"""The choice-usage tables (harness/report/choice_usage.py) from selection.csv's eval_<choice> /
train_<choice> pairs, with known answers on synthetic records."""

from __future__ import annotations

import pandas as pd

from harness.report.build import ReportOptions, build_report
from harness.report.records import choice_usage, load_records, read_selection
from tests.test_report_helpers import selection_rows, write_run


def _usage_rows(eval_shares: list[dict[str, float]], train_shares: list[dict[str, float]], points=(0, 1500, 3000)) -> list[dict]:
    rows = []
    for steps, ev, tr in zip(points, eval_shares, train_shares, strict=True):
        row = {"env_steps": steps, "phase": "offline" if steps == 0 else "online", "primitives_eval": 10}
        row |= {f"eval_{c}": v for c, v in ev.items()} | {f"train_{c}": v for c, v in tr.items()}
        rows.append(row)
    return rows


NONE = {"atomic": 0.0, "reach": 0.0, "grasp": 0.0}


SEEDS = {  # seed: (eval shares at 0 / 1500 / 3000, train shares at 0 / 1500 / 3000, final success)
    0: ([{"atomic": 1.0, "reach": 0.0, "grasp": 0.0}, {"atomic": 0.5, "reach": 0.5, "grasp": 0.0}, {"atomic": 0.2, "reach": 0.4, "grasp": 0.4}], [NONE, {"atomic": 0.8, "reach": 0.2, "grasp": 0.0}, {"atomic": 0.6, "reach": 0.2, "grasp": 0.2}], 0.1),
    1: ([{"atomic": 1.0, "reach": 0.0, "grasp": 0.0}, {"atomic": 1.0, "reach": 0.0, "grasp": 0.0}, {"atomic": 0.0, "reach": 0.6, "grasp": 0.4}], [NONE, {"atomic": 0.6, "reach": 0.2, "grasp": 0.2}, {"atomic": 0.4, "reach": 0.4, "grasp": 0.2}], 0.3),
}


def _write_two_seeds(results):
    for seed, (eval_shares, train_shares, final) in SEEDS.items():
        write_run(results, "maple", "lift", seed, (0.0, 0.0, final), selection=_usage_rows(eval_shares, train_shares))


def test_choice_usage_reads_only_complete_eval_train_pairs_in_their_logged_order(tmp_path):
    path = tmp_path / "selection.csv"
    pd.DataFrame([{"env_steps": 0, "eval_reach": 0.25, "train_reach": 0.0, "eval_atomic": 0.75, "train_atomic": 0.0, "eval_only": 1.0, "redundancy": 0.3}]).to_csv(path, index=False)
    usage = choice_usage(read_selection(path))
    assert list(usage[usage["source"] == "eval"]["choice"]) == ["reach", "atomic"]
    assert set(usage["choice"]) == {"reach", "atomic"}  # eval_only has no train_ twin; redundancy is no choice
    assert dict(zip(usage[usage["source"] == "eval"]["choice"], usage[usage["source"] == "eval"]["fraction"], strict=True)) == {"reach": 0.25, "atomic": 0.75}


def test_a_selection_csv_without_usage_pairs_gives_no_usage_rows(tmp_path):
    write_run(tmp_path / "r", "e2dt", "lift", 0, (0.0, 0.2, 0.4), selection=selection_rows([0.2, 0.3], [0.5, 0.6]))
    assert load_records(tmp_path / "r").usage.empty


def test_the_usage_table_is_the_mean_share_over_seeds_eval_then_train(tmp_path):
    results = tmp_path / "results"
    _write_two_seeds(results)
    write_run(results, "e2dt", "lift", 0, (0.0, 0.2, 0.4), selection=selection_rows([0.2, 0.3], [0.5, 0.6]))
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=20))
    assert "tables/choice_usage_e2dt.md" not in report.files
    md = report.files["tables/choice_usage_maple.md"].decode()
    lines = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]] for line in md.splitlines() if line.startswith("| lift")}
    assert lines["lift @ 0 (n=2)"] == ["100 / —", "0 / —", "0 / —"]  # no training choices before the first evaluation
    assert lines["lift @ 1,500 (n=2)"] == ["75 / 70", "25 / 20", "0 / 10"]
    assert lines["lift @ 3,000 (n=2)"] == ["10 / 50", "50 / 30", "40 / 20"]
    assert "| Task @ env steps | atomic | reach | grasp |" in md
    results_csv = report.files["results.csv"].decode()
    assert "choice_usage,lift,maple,,eval_share_reach,3000,0.5,,,2" in results_csv
    assert "choice_usage,lift,maple,,train_share_atomic,0," not in results_csv


def test_the_usage_table_is_in_the_index_under_its_section(tmp_path):
    results = tmp_path / "results"
    _write_two_seeds(results)
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=20))
    index = report.files["index.md"].decode()
    assert "Choice usage" in index and "choice_usage_maple" in index
    assert r"\texttt{eval\_<choice>}" in report.files["tables/choice_usage_maple.tex"].decode()


def test_a_variant_row_gets_its_own_table_under_a_plain_file_name(tmp_path):
    results = tmp_path / "results"
    eval_shares, train_shares, final = SEEDS[0]
    write_run(results, "maple", "lift", 0, (0.0, 0.0, final), selection=_usage_rows(eval_shares, train_shares))
    write_run(results, "maple", "lift", 0, (0.0, 0.0, final), overrides={"offline_logs": "none"}, selection=_usage_rows(train_shares, eval_shares))
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=20, variants=True))
    assert {"tables/choice_usage_maple.md", "tables/choice_usage_maple_offline_logs_none.md"} <= set(report.files)
    assert "MAPLE (offline_logs=none): choice usage" in report.files["tables/choice_usage_maple_offline_logs_none.md"].decode()
