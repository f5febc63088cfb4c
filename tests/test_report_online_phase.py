"""The report's online-phase diagnostics (harness/report/online_gain.py, online_phase.py): the
headline's online gain, the exploration gap, the online batch share, their absence in older
records, and the rollout-vs-evaluation figure, with known answers on synthetic records."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from harness.records.csv_log import CsvLog
from harness.report.build import ReportOptions, build_report
from harness.report.records import load_records, online_episodes
from harness.report.statistics import mean_estimate
from tests.test_report_helpers import write_run

REPS = 200


def write_train(folder, returns: list[float], *, steps: list[int] | None = None, share: list[float] | None = None, targets: tuple[float, float, float] | None = None, offline_rows: int = 2) -> None:
    """train.csv as the DT family writes it: offline rows (no episode), then one online row per
    rollout episode; the new columns only when given (records before them lack them)."""
    log = CsvLog(folder.csv("train"))
    for i in range(offline_rows):
        log.append({"env_steps": 0, "wall_s": 0.1 * i, "phase": "offline", "step": 100 * (i + 1), "loss": 1.0, "episode_return": math.nan, "episode_success": math.nan, "episode_length": math.nan})
    steps = steps or [100 * (i + 1) for i in range(len(returns))]
    for i, (ret, at) in enumerate(zip(returns, steps, strict=True)):
        row = {"env_steps": at, "wall_s": 1.0 + i, "phase": "online", "step": 100 * offline_rows, "loss": 1.0, "episode_return": ret, "episode_success": float(ret >= 5), "episode_length": 100}
        if share is not None:
            row["online_batch_share"] = share[i]
        if targets is not None:
            row |= dict(zip(("rollout_target", "eval_target", "g_star"), targets, strict=True))
        log.append(row)


def _rows(report, item: str) -> dict[tuple[str, str, str], dict]:
    return {(r["task"], r["method"], r["metric"]): r for r in report.rows if r["item"] == item}


def _seeds(report) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(report.files["tables/online_phase_seeds.csv"].decode())))


def test_the_headline_online_gain_is_final_minus_step0_per_run_then_the_mean_over_seeds(tmp_path):
    # eval.csv success_once at 0 / 1500 / 3000 env steps; gains 30, 30, 0 points for E²DT, 0 for DT
    for seed, curve in enumerate([(0.2, 0.1, 0.5), (0.1, 0.0, 0.4), (0.3, 0.9, 0.3)]):
        write_run(tmp_path, "e2dt", "nut_assembly", seed, curve)
        write_run(tmp_path, "dt", "nut_assembly", seed, (0.2, 0.5, 0.2))
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    rows = _rows(report, "headline")
    ours = rows[("nut_assembly", "e2dt", "online_gain_points")]
    expected = mean_estimate(np.array([30.0, 30.0, 0.0]), REPS)
    assert ours["value"] == pytest.approx(20.0) and ours["n_seeds"] == 3 and ours["versus"] == "dt"
    assert (ours["ci_low"], ours["ci_high"]) == (pytest.approx(expected.low), pytest.approx(expected.high))
    assert 0.0 <= ours["ci_low"] <= 20.0 <= ours["ci_high"] <= 30.0 + 1e-9
    dt = rows[("nut_assembly", "dt", "online_gain_points")]
    assert dt["value"] == pytest.approx(0.0) and dt["ci_low"] == pytest.approx(0.0) and dt["ci_high"] == pytest.approx(0.0)
    table = report.files["tables/headline_e2dt_vs_dt.md"].decode()
    assert "E²DT online gain, points [95% CI]" in table and "DT online gain, points [95% CI]" in table
    assert "| +20.0 [" in table and "| +0.0 [+0.0, +0.0] |" in table
    # the online section's gain is the same number
    assert _rows(report, "online_phase")[("nut_assembly", "e2dt", "online_gain_points")]["value"] == pytest.approx(20.0)


def test_a_run_without_a_step0_evaluation_has_no_gain(tmp_path):
    for seed in range(2):
        write_run(tmp_path, "e2dt", "lift", seed, (0.1, 0.5), points=(1500, 3000))
        write_run(tmp_path, "dt", "lift", seed, (0.1, 0.3, 0.5))
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    row = _rows(report, "headline")[("lift", "e2dt", "online_gain_points")]
    assert row["value"] is None and row["n_seeds"] == 0  # results.csv: an empty value
    table = report.files["tables/headline_e2dt_vs_dt.md"].decode()
    assert "no run of the method has an evaluation at 0 env steps" in table
    assert _rows(report, "headline")[("lift", "dt", "online_gain_points")]["value"] == pytest.approx(40.0)


def test_the_exploration_gap_is_the_first_five_rollouts_against_the_step0_evaluation(tmp_path):
    # write_run's eval return is 10 x success_once: step-0 returns 2.0 and 4.0
    a = write_run(tmp_path, "e2dt", "nut_assembly", 0, (0.2, 0.3, 0.4))
    write_train(a, [1.0, 1.0, 1.0, 1.0, 1.0, 100.0, 100.0])  # episodes after the 5th do not count
    b = write_run(tmp_path, "e2dt", "nut_assembly", 1, (0.4, 0.3, 0.4))
    write_train(b, [1.0, 2.0, 3.0, 4.0, 5.0])
    c = write_run(tmp_path, "e2dt", "nut_assembly", 2, (0.0, 0.3, 0.4))  # step-0 return 0: no ratio
    write_train(c, [3.0, 3.0])
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    seeds = {int(r["seed"]): r for r in _seeds(report)}
    assert float(seeds[0]["first_return"]) == pytest.approx(1.0) and float(seeds[0]["exploration_ratio"]) == pytest.approx(0.5)
    assert float(seeds[1]["first_return"]) == pytest.approx(3.0) and float(seeds[1]["exploration_ratio"]) == pytest.approx(0.75)
    assert float(seeds[1]["first_success"]) == pytest.approx(0.2) and int(seeds[0]["online_episodes"]) == 7
    assert seeds[2]["exploration_ratio"] == "" and int(seeds[2]["first_episodes"]) == 2
    rows = _rows(report, "online_phase")
    ratio = rows[("nut_assembly", "e2dt", "exploration_return_ratio")]
    assert ratio["value"] == pytest.approx(0.625) and ratio["n_seeds"] == 2
    assert rows[("nut_assembly", "e2dt", "step0_return")]["value"] == pytest.approx(2.0)
    assert rows[("nut_assembly", "e2dt", "first_rollouts_return")]["value"] == pytest.approx((1.0 + 3.0 + 3.0) / 3)
    table = report.files["tables/online_phase.md"].decode()
    assert "| NutAsm — E²DT | 3 | 2.0 / 20.0 | 2.3 / 6.7 | 0.62 [0.50, 0.75] [n=2/5] |" in table


def test_the_online_batch_share_is_a_mean_over_the_rows_that_log_it(tmp_path):
    a = write_run(tmp_path, "dt", "lift", 0, (0.2, 0.3, 0.4))
    write_train(a, [1.0, 2.0, 3.0, 4.0], share=[0.0, 0.2, 0.4, 0.6], targets=(50.0, 100.0, 100.0))
    b = write_run(tmp_path, "dt", "lift", 1, (0.2, 0.3, 0.4))
    write_train(b, [1.0, 2.0], share=[0.5, 0.7], targets=(70.0, 120.0, 110.0))
    c = write_run(tmp_path, "dt", "lift", 2, (0.2, 0.3, 0.4))
    write_train(c, [1.0, 2.0])  # written before the column existed
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    rows = _rows(report, "online_phase")
    share = rows[("lift", "dt", "online_batch_share_pct")]
    assert share["value"] == pytest.approx((30.0 + 60.0) / 2) and share["n_seeds"] == 2
    assert rows[("lift", "dt", "rollout_target")]["value"] == pytest.approx(60.0)
    assert rows[("lift", "dt", "g_star")]["value"] == pytest.approx(105.0)
    seeds = {int(r["seed"]): r for r in _seeds(report)}
    assert float(seeds[0]["online_batch_share"]) == pytest.approx(0.3) and int(seeds[0]["share_rows"]) == 4
    assert seeds[2]["online_batch_share"] == "" and int(seeds[2]["share_rows"]) == 0
    assert "| 60.0 / 110.0 / 105.0 |" in report.files["tables/online_phase.md"].decode()


def test_records_without_the_new_columns_show_dashes(tmp_path):
    for seed in range(2):
        write_train(write_run(tmp_path, "e2dt", "lift", seed, (0.2, 0.3, 0.4)), [1.0, 2.0, 3.0])
    no_train = write_run(tmp_path, "relo", "lift", 0, (0.2, 0.3, 0.5))  # no train.csv at all
    assert not no_train.csv("train").exists()
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    table = report.files["tables/online_phase.md"].decode()
    e2dt_line = next(line for line in table.splitlines() if line.startswith("| lift — E²DT |"))
    assert e2dt_line.count("—") == 1 + 1 + 3  # the row label's dash, the share, the three targets
    relo_line = next(line for line in table.splitlines() if line.startswith("| lift — ReLo |"))
    assert "| — / — |" in relo_line and relo_line.endswith("| 30.0 [n=1/5] |")  # no rollouts, but an online gain
    rows = _rows(report, "online_phase")
    assert rows[("lift", "e2dt", "online_batch_share_pct")]["value"] is None and rows[("lift", "e2dt", "online_batch_share_pct")]["n_seeds"] == 0
    assert math.isnan(rows[("lift", "e2dt", "eval_target")]["value"])
    assert "---" in report.files["tables/online_phase.tex"].decode()
    online = load_records(tmp_path).online
    assert list(online["episode"]) == [0, 1, 2, 0, 1, 2] and online["online_batch_share"].isna().all()


def test_other_methods_train_rows_are_left_out(tmp_path):
    sac = write_run(tmp_path, "sac", "lift", 0, (0.2, 0.3, 0.4))
    write_train(sac, [1.0, 2.0])
    assert len(online_episodes(sac.csv("train"))) == 2  # read, but the section is the DT family's
    report = build_report(ReportOptions(results=tmp_path, out=tmp_path / "out", reps=REPS))
    assert "tables/online_phase.md" not in report.files and "figures/online_returns.png" not in report.files
    assert not any(r["item"] in ("online_phase", "online_returns") for r in report.rows)


def test_the_figure_bins_rollouts_into_the_intervals_between_evaluations_and_renders_the_same_bytes(tmp_path):
    # evaluations at 0 / 1500 / 3000 (returns 10 x success_once); episodes ending at 500, 1000, 1500
    # fall in (0, 1500], those at 2000 and 3100 (past the last point) in (1500, 3000]
    for seed, shift in ((0, 0.0), (1, 2.0)):
        folder = write_run(tmp_path, "e2dt", "lift", seed, (0.2, 0.4, 0.6))
        write_train(folder, [1.0 + shift, 2.0 + shift, 3.0 + shift, 10.0 + shift, 20.0 + shift], steps=[500, 1000, 1500, 2000, 3100])
        write_run(tmp_path, "dt", "lift", seed, (0.2, 0.4, 0.6))  # no train.csv: not in the figure
    first = build_report(ReportOptions(results=tmp_path, out=tmp_path / "a", reps=REPS))
    second = build_report(ReportOptions(results=tmp_path, out=tmp_path / "b", reps=REPS))
    png, pdf = first.files["figures/online_returns.png"], first.files["figures/online_returns.pdf"]
    assert png.startswith(b"\x89PNG") and pdf.startswith(b"%PDF")
    assert png == second.files["figures/online_returns.png"] and pdf == second.files["figures/online_returns.pdf"]
    rows = [r for r in first.rows if r["item"] == "online_returns"]
    rollouts = {r["x"]: r["value"] for r in rows if r["metric"] == "rollout_return" and r["method"] == "e2dt"}
    assert rollouts == {750.0: pytest.approx(3.0), 2250.0: pytest.approx(16.0)}  # seeds' means 2 and 4, then 15 and 17
    evals = {r["x"]: r["value"] for r in rows if r["metric"] == "eval_return" and r["method"] == "e2dt"}
    assert evals == {0: pytest.approx(2.0), 1500: pytest.approx(4.0), 3000: pytest.approx(6.0)}
    assert not any(r["method"] == "dt" for r in rows)
    index = first.files["index.md"].decode()
    assert "## Online phase" in index and "figures/online_returns.png" in index
    assert index.index("## Sample efficiency") < index.index("## Online phase")
