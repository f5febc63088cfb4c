"""The measured numbers of the docs' most quoted tables, re-derived from the committed records.

Each test parses one table or sentence of a doc and compares its numbers with the records they
were copied from, at the precision the doc prints; it fails when either side changes (the
bootstrap CIs of the lift and nut_assembly calibration rows are left out; the other rows' and the
ManiSkill sentences' CIs are re-derived from their records):

- README.md, "What it ends with today" (the main job) against
  reports/calibration/records/nut_assembly-quick-ep200-off8000 (eval.csv, summary.json);
- README.md, "The reference benchmark: what it shows" (v1's table) against
  reports/reference-2026-12-15 (results.csv and each run's last eval.csv row);
- tasks/README.md, "Calibration": the lift and nut_assembly rows against reports/calibration
  and reports/online records;
- methods/README.md, "synther vs sac at `medium`" against reports/baselines/records;
- tasks/maniskill/README.md and tasks/mycobot/README.md, "Calibration at `medium`" (each
  calibrated task's step-0 and final mean [95 % CI] over its 3 pilot seeds) against
  reports/calibration/records;
- reports/reference/README.md, "What is done, what is left" (v2's ledger) against the finished
  runs in reports/reference/records, and the same section of reports/maniskill/README.md and
  reports/sensitivity/README.md against theirs;
- reports/online/README.md, "Made again" (selection during pretraining) against
  reports/online/records and v2's default runs of the same seeds, and its `medium_long` table
  against reports/online/records.

Reading only markdown, CSV and JSON, it runs in about 2 s (1.7 s for the first 4 tests, 2026-12-21).
"""

from __future__ import annotations

import csv
import itertools
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from harness.report.statistics import mean_estimate

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
# README.md's claims table and the markdown-table reader it is made with
from claims_overview import README_REPORTS, overview  # noqa: E402
from claims_overview import table_rows as _rows  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
NUMBER = re.compile(r"-?\d[\d,]*(?:\.\d+)?")
# Table I task labels of the rendered tables, as README.md's sentences name them
TASK_WORDS = {"BlockStack": "Block Stack", "DoorOpen": "Door Open", "PickPlace": "Pick Place"}


def _flat(path: str) -> str:
    return " ".join((REPO / path).read_text(encoding="utf-8").split())


def _table(path: str, header_start: str) -> list[list[str]]:
    """The body rows (cells stripped) of the markdown table whose header line starts so."""
    return _rows((REPO / path).read_text(encoding="utf-8").splitlines(), header_start)


def _numbers(text: str) -> list[str]:
    return NUMBER.findall(text)


def _printed(value: float, like: str) -> str:
    """`value` printed as the doc printed `like`: the same decimals, thousands commas."""
    decimals = len(like.split(".")[1]) if "." in like else 0
    return f"{value:,.{decimals}f}"


def _assert_printed(doc: list[str], values: list[float], where: str) -> None:
    assert len(doc) == len(values), f"{where}: {doc} against {len(values)} record values"
    assert doc == [_printed(v, d) for v, d in zip(values, doc, strict=True)], f"{where}: doc {doc}, records {values}"


def _evals(run: Path) -> list[dict]:
    with (run / "eval.csv").open() as f:
        return list(csv.DictReader(f))


def _summary(run: Path) -> dict:
    return json.loads((run / "summary.json").read_text())


def test_readme_main_job_matches_its_calibration_records():
    run = REPO / "reports/calibration/records/nut_assembly-quick-ep200-off8000/quick/nut_assembly/e2dt/default/seed0"
    text = _flat("README.md")
    match = re.search(
        r"final success (\S+) \(seed 0; evaluations (\S+) / (\S+) / (\S+) at 0 / 1,500 / 3,000 env steps over "
        r"(\d+) episodes each, return (\S+) / (\S+) / (\S+); ([\d,]+) s of wall time",
        text,
    )
    assert match, "README.md's main-job sentence changed shape; update this test with it"
    final, *rest = match.groups()
    evals = _evals(run)
    summary = _summary(run)
    assert [int(r["env_steps"]) for r in evals] == [0, 1500, 3000]
    _assert_printed([final], [summary["final_success_once"]], "final success")
    _assert_printed(rest[:3], [float(r["success_once"]) for r in evals], "evaluations")
    assert {int(r["episodes"]) for r in evals} == {int(rest[3])}
    _assert_printed(rest[4:7], [float(r["return"]) for r in evals], "returns")
    _assert_printed(rest[7:], [summary["wall_s"]], "wall")


def test_readme_reference_v1_table_matches_its_frozen_records():
    folder = REPO / "reports/reference-2026-12-15"
    with (folder / "results.csv").open() as f:
        results = {(r["item"], r["method"], r["metric"]): r for r in csv.DictReader(f) if r["task"] == "nut_assembly"}
    finals: dict[str, list[float]] = {}
    for spec_file in sorted((folder / "records/medium/nut_assembly").glob("*/*/seed*/spec.json")):
        spec = json.loads(spec_file.read_text())
        key = spec["method"] + "".join(f"[{k}={v}]" for k, v in sorted(spec["overrides"].items()))
        finals.setdefault(key, []).append(float(_evals(spec_file.parent)[-1]["success_once"]))

    def estimate(item: str, method: str, metric: str) -> list[float]:
        row = results[(item, method, metric)]
        return [float(row[column]) for column in ("value", "ci_low", "ci_high")]

    labels = {"`dt`": "dt", "`e2dt`": "e2dt", "`e2dt --set is_exponent=0.5`": "e2dt[is_exponent=0.5]"}
    rows = _table("README.md", "| method | final success % | per-seed final |")
    assert len(rows) == 6
    for method_cell, success, per_seed, redundancy, diversity in rows:
        label = method_cell.split(" (")[0]
        method = labels.get(label, label.strip("`"))
        _assert_printed(_numbers(success), estimate("table1_robosuite", method, "success_pct"), f"{method} success")
        _assert_printed(_numbers(per_seed), finals[method], f"{method} per-seed finals")
        if redundancy == "—":  # relo: no selection diagnostics in Table III
            assert ("table3_ablation_nut_assembly", method, "redundancy_pct") not in results
            continue
        _assert_printed(_numbers(redundancy), estimate("table3_ablation_nut_assembly", method, "redundancy_pct"), f"{method} redundancy")
        _assert_printed(_numbers(diversity), estimate("table3_ablation_nut_assembly", method, "diversity"), f"{method} diversity")


def _step0_final_minutes(records: Path) -> tuple[list[float], list[float], list[float]]:
    runs = sorted(records.glob("seed*"), key=lambda p: int(p.name[4:]))
    step0 = [float(_evals(r)[0]["success_once"]) for r in runs]
    final = [_summary(r)["final_success_once"] for r in runs]
    minutes = [_summary(r)["wall_s"] / 60 for r in runs]
    return step0, final, minutes


def test_tasks_readme_calibration_rows_match_their_pilots():
    rows = {(r[0], r[1]): r for r in _table("tasks/README.md", "| task | profile | calibration | DT step-0 success")}
    calibration = REPO / "reports/calibration/records"

    # lift at medium, 5 logs: "0.45 / 0.35 / 0.15 = 0.32 [...]", final likewise, "33–50 min"
    step0, final, minutes = _step0_final_minutes(calibration / "lift-ep5/medium/lift/dt/default")
    _, _, _, step0_cell, final_cell, wall_cell, _ = rows[("lift", "medium")]
    _assert_printed(_numbers(step0_cell)[:4], [*step0, sum(step0) / 3], "lift step 0")
    _assert_printed(_numbers(final_cell)[:4], [*final, sum(final) / 3], "lift final")
    _assert_printed(_numbers(wall_cell), [min(minutes), max(minutes)], "lift walls")

    # nut_assembly at quick, the main job: "e2dt seed 0: 0.50 (10 episodes)", "0.50", "31 min"
    run = calibration / "nut_assembly-quick-ep200-off8000/quick/nut_assembly/e2dt/default/seed0"
    _, _, _, step0_cell, final_cell, wall_cell, _ = rows[("nut_assembly", "quick")]
    step0_row = _evals(run)[0]
    _assert_printed(_numbers(step0_cell.split(": ")[1]), [float(step0_row["success_once"]), float(step0_row["episodes"])], "nut quick step 0")
    _assert_printed(_numbers(final_cell), [_summary(run)["final_success_once"]], "nut quick final")
    _assert_printed(_numbers(wall_cell), [_summary(run)["wall_s"] / 60], "nut quick wall")

    # nut_assembly at medium: the profile's 100 logs (reports/online, 5 seeds) and 200 logs tried (3 seeds)
    step0_100, final_100, _ = _step0_final_minutes(REPO / "reports/online/records/medium/nut_assembly/dt/default")
    step0_200, final_200, minutes_200 = _step0_final_minutes(calibration / "nut_assembly-ep200/medium/nut_assembly/dt/default")
    _, _, calibration_cell, step0_cell, final_cell, wall_cell, _ = rows[("nut_assembly", "medium")]
    _assert_printed(_numbers(calibration_cell.split("logs give ")[1])[:6], [*step0_100, sum(step0_100) / 5], "nut 100 logs step 0")
    _assert_printed(_numbers(step0_cell.split("tried: ")[1])[:4], [*step0_200, sum(step0_200) / 3], "nut 200 logs step 0")
    _assert_printed([_numbers(final_cell)[1], _numbers(final_cell)[3]], [sum(final_100) / 5, sum(final_200) / 3], "nut finals")
    _assert_printed(_numbers(wall_cell), [min(minutes_200), max(minutes_200)], "nut 200 logs walls")

    # block_stack, door_open, pick_place at medium: v2's dt runs (reports/reference/records), beside
    # the step-0 pilots (no records): per seed, then the mean [95 % CI] of the report's bootstrap
    for task, commit in (("block_stack", "38785ab"), ("door_open", "e78362e"), ("pick_place", "f3da57d")):
        step0, final, minutes = _step0_final_minutes(REPO / f"reports/reference/records/medium/{task}/dt/default")
        _, _, _, step0_cell, final_cell, wall_cell, _ = rows[(task, "medium")]
        for cell, values, what in ((step0_cell.split(f"v2's dt runs ({commit}): ")[1], step0, "step 0"), (final_cell.split("final episodes: ")[1], final, "final")):
            ci = mean_estimate(np.array(values))
            _assert_printed(_numbers(cell)[: len(values) + 3], [*values, ci.value, ci.low, ci.high], f"{task} v2 {what}")
        _assert_printed(_numbers(wall_cell.split("; ")[1])[:2], [min(minutes), max(minutes)], f"{task} v2 walls")


@pytest.mark.parametrize(
    ("readme", "pilots"),
    [
        ("tasks/maniskill/README.md", (("pick_cube", "pick_cube-medium"), ("stack_cube", "stack_cube-mix-expert60"), ("rotate_valve", "rotate_valve-ep20"))),
        ("tasks/mycobot/README.md", (("target_grasp", "target_grasp-medium"), ("high_shelf", "high_shelf-ep30"), ("stacking", "stacking-ep300"))),
    ],
)
def test_calibration_sentences_match_their_pilots(readme, pilots):
    # "<task> is in the band ...: step 0 M [L, H], final M [L, H]", the mean [95 % CI] over the 3
    # seeds of the calibration pilots (reports/calibration/records)
    text = " ".join((REPO / readme).read_text().split())
    calibration = REPO / "reports/calibration/records"
    for task, folder in pilots:
        step0, final, _ = _step0_final_minutes(calibration / folder / "medium" / task / "dt" / "default")
        assert len(step0) == 3, f"{task}: {len(step0)} pilot seeds"
        sentence = text.split(f"{task} is in the band")[1]
        for cell, values, what in ((sentence.split("step 0 ")[1], step0, "step 0"), (sentence.split("final ")[1], final, "final")):
            ci = mean_estimate(np.array(values))
            _assert_printed(_numbers(cell)[:3], [ci.value, ci.low, ci.high], f"{task} {what}")


def test_methods_readme_synther_vs_sac_medium_table_matches_the_baselines_records():
    records = REPO / "reports/baselines/records/medium"
    rows = _table("methods/README.md", "| task | seed | synther success_once 0 / 3000 / 6000 |")
    assert {(r[0], r[1]) for r in rows} == {(t, s) for t in ("lift", "pick_place") for s in "012"}
    for task, seed, *cells in rows:
        for method, (success, returns, wall) in (("synther", cells[:3]), ("sac", cells[3:])):
            run = records / task / method / "default" / f"seed{seed}"
            evals = _evals(run)
            where = f"{task} seed {seed} {method}"
            _assert_printed(_numbers(success), [float(r["success_once"]) for r in evals], f"{where} success")
            _assert_printed(_numbers(returns), [float(r["return"]) for r in evals], f"{where} return")
            _assert_printed(_numbers(wall.split(" s")[0]), [_summary(run)["wall_s"]], f"{where} wall")


# v2's ledger columns -> (method, overrides) of the runs they count
LEDGER_ARMS = {
    "dt": ("dt", {}),
    "e2dt": ("e2dt", {}),
    "e2dt β = 0.5": ("e2dt", {"is_exponent": 0.5}),
    "e2dt-quality-only": ("e2dt-quality-only", {}),
    "e2dt-diversity-only": ("e2dt-diversity-only", {}),
    "relo": ("relo", {}),
    "her": ("her", {}),
}
# the same arms as the (method, overrides JSON) that _finished_runs keys its runs by
V2_ARMS = {(method, json.dumps(overrides, sort_keys=True)) for method, overrides in LEDGER_ARMS.values()}


def test_reference_v2_ledger_lists_the_finished_runs():
    runs = _finished_runs(REPO / "reports/reference/records", "medium")
    finished = {key: {run[0] for run in seeds} for key, seeds in runs.items() if key[1:] in V2_ARMS}
    header = next(line for line in (REPO / "reports/reference/README.md").read_text().splitlines() if line.startswith("| task | dt |"))
    columns = [cell.strip() for cell in header.strip("|").split("|")][1:-1]  # the arms, not task and commit
    assert set(columns) == set(LEDGER_ARMS)
    listed: dict[tuple[str, str, str], set[int]] = {}
    for row in _table("reports/reference/README.md", "| task | dt |"):
        for arm, cell in zip(columns, row[1:], strict=False):
            method, overrides = LEDGER_ARMS[arm]
            seeds = {int(n) for n in re.findall(r"\d+", cell)} if cell not in ("", "—") else set()
            if seeds:
                listed[(row[0], method, json.dumps(overrides, sort_keys=True))] = seeds
    assert listed == finished


def _finished_runs(records: Path, budget: str = "*") -> dict[tuple[str, str, str], list[tuple[int, float, float, str]]]:
    """Each (task, method, overrides) of `records` (of one budget, or of all) with its finished seeds
    in order, as (seed, final success_once, wall_s, commit's first 7 characters)."""
    runs: dict[tuple[str, str, str], list[tuple[int, float, float, str]]] = {}
    for summary in records.glob(f"{budget}/*/*/*/seed*/summary.json"):
        run = summary.parent
        spec = json.loads((run / "spec.json").read_text())
        commit = json.loads((run / "status.json").read_text())["git_commit"][:7]
        summary = _summary(run)
        key = (spec["task"], spec["method"], json.dumps(spec["overrides"], sort_keys=True))
        runs.setdefault(key, []).append((spec["seed"], summary["final_success_once"], summary["wall_s"], commit))
    return {key: sorted(seeds) for key, seeds in runs.items()}


def _assert_ledger_row(row: list[str], runs: list[tuple[int, float, float, str]], where: str) -> None:
    """One "| seeds | finals | wall | commit |" ledger row against its finished runs: the seeds, each
    final success at 2 decimals, the wall range in minutes ("a–b min", or "a min" where both round
    alike) and the commits."""
    seeds, finals, wall, commit = row
    assert [int(n) for n in re.findall(r"\d+", seeds)] == [r[0] for r in runs], f"{where}: seeds"
    _assert_printed(_numbers(finals), [r[1] for r in runs], f"{where}: finals")
    low, high = (f"{w / 60:.0f}" for w in (min(r[2] for r in runs), max(r[2] for r in runs)))
    assert wall == (f"{low} min" if low == high else f"{low}–{high} min"), f"{where}: wall {wall}, records {low}–{high} min"
    assert set(re.findall(r"\b[0-9a-f]{7}\b", commit)) == {r[3] for r in runs}, f"{where}: commit"


def test_reference_baselines_ledger_lists_the_finished_runs():
    """reports/reference/README.md, issue 32's baselines on Table I: one row per (task, method) of the
    runs outside v2's arms."""
    runs = {key: seeds for key, seeds in _finished_runs(REPO / "reports/reference/records", "medium").items() if key[1:] not in V2_ARMS}
    rows = _table("reports/reference/README.md", "| task | baseline | seeds |")
    assert {(r[0], r[1], "{}") for r in rows} == set(runs)
    for task, method, *rest in rows:
        _assert_ledger_row(rest, runs[(task, method, "{}")], f"{task} {method}")


def test_maniskill_report_ledger_lists_the_finished_runs():
    """reports/maniskill/README.md, "What is done, what is left": one row per (task, method)."""
    runs = _finished_runs(REPO / "reports/maniskill/records")
    rows = _table("reports/maniskill/README.md", "| task | method | seeds |")
    assert {(r[0], r[1], "{}") for r in rows} == set(runs)
    for task, method, *rest in rows:
        _assert_ledger_row(rest, runs[(task, method, "{}")], f"{task} {method}")


# the sensitivity ledger's point labels: "<symbol> <value>" per swept parameter, "default (...)"
SENSITIVITY_SYMBOLS = {"k_over_n": "k/N", "eta": "η", "H": "H", "K": "K"}


def test_sensitivity_report_ledger_lists_the_finished_runs():
    """reports/sensitivity/README.md, "What is done, what is left": one row per sweep point."""
    runs = _finished_runs(REPO / "reports/sensitivity/records")
    labels = {}
    for key in runs:
        ((name, value),) = json.loads(key[2]).items() or [("default", None)]
        labels["default" if value is None else f"{SENSITIVITY_SYMBOLS[name]} {value:,g}"] = key
    rows = _table("reports/sensitivity/README.md", "| point | seeds |")
    assert sorted(r[0].split(" (")[0] for r in rows) == sorted(labels)
    for point, *rest in rows:
        _assert_ledger_row(rest, runs[labels[point.split(" (")[0]]], point)


def _seed_rows(path: str, header_start: str, records: Path) -> list[list[str]]:
    """A per-seed README table's rows, checked to list exactly the seeds recorded under `records`."""
    rows = _table(path, header_start)
    assert sorted(int(r[0]) for r in rows) == sorted(int(p.name[4:]) for p in records.glob("seed*"))
    return rows


def _recorded_unless_dash(run: Path, cell: str, where: str) -> list[dict] | None:
    """The evaluations of the run a table cell quotes; None where the cell is "—", which must mean
    the run is not recorded (a recorded run belongs in the table)."""
    if cell == "—":
        assert not (run / "summary.json").exists(), f"{where}: the run is recorded; put it in the table"
        return None
    return _evals(run)


def test_online_readme_selection_during_pretraining_table_matches_its_records():
    """reports/online/README.md, "Made again": e2dt with select_during_pretraining (v2's protocol)
    beside v2's default dt and e2dt runs of the same seed; "—" where that run is not recorded."""
    selected = REPO / "reports/online/records/medium/nut_assembly/e2dt/set-79a5037f8c"
    reference = REPO / "reports/reference/records/medium/nut_assembly"
    rows = _seed_rows("reports/online/README.md", "| seed | success_once at 0 / 3,000 / 6,000 env steps (20 / 20 / 100 episodes)", selected)
    for seed, success, returns, stage, gain, defaults, wall in rows:
        run = selected / f"seed{seed}"
        evals = _evals(run)
        assert [int(r["episodes"]) for r in evals] == [20, 20, 100]
        _assert_printed(_numbers(success), [float(r["success_once"]) for r in evals], f"seed {seed} success")
        _assert_printed(_numbers(returns), [float(r["return"]) for r in evals], f"seed {seed} return")
        _assert_printed(_numbers(stage), [float(r["max_stage"]) for r in evals], f"seed {seed} stage")
        _assert_printed(_numbers(gain), [float(evals[-1]["success_once"]) - float(evals[0]["success_once"])], f"seed {seed} gain")
        _assert_printed(_numbers(wall)[:1], [_summary(run)["wall_s"] / 60], f"seed {seed} wall")
        for method, cell in zip(("dt", "e2dt"), defaults.split(" / "), strict=True):
            ends = _recorded_unless_dash(reference / method / "default" / f"seed{seed}", cell, f"seed {seed}, {method}'s v2 run")
            if ends is None:
                continue
            _assert_printed(_numbers(cell), [float(ends[0]["success_once"]), float(ends[-1]["success_once"])], f"seed {seed} v2 {method}")


def _online_rows(run: Path) -> list[dict]:
    with (run / "train.csv").open() as f:
        return [r for r in csv.DictReader(f) if r["phase"] == "online" and r["episode_return"] not in ("", "nan")]


def _assert_evals_and_rollouts(run: Path, success: str, returns: str, successes: str, where: str) -> tuple[list[dict], list[dict], float]:
    """A per-seed row's evaluation success and return cells and its "k of n" rollout successes
    against the run's records; returns (evals, online episodes, mean return of the first 5)."""
    evals, episodes = _evals(run), _online_rows(run)
    _assert_printed(_numbers(success), [float(r["success_once"]) for r in evals], f"{where} success")
    _assert_printed(_numbers(returns), [float(r["return"]) for r in evals], f"{where} return")
    _assert_printed(_numbers(successes), [sum(float(r["episode_success"]) > 0 for r in episodes), len(episodes)], f"{where} rollout successes")
    return evals, episodes, sum(float(r["episode_return"]) for r in episodes[:5]) / 5


def test_online_readme_medium_long_table_matches_its_records():
    """reports/online/README.md, "A three times longer online phase": each seed's evaluations,
    first rollouts against the step-0 evaluation, rollout successes, mean online batch share, wall."""
    records = REPO / "reports/online/records/medium_long/nut_assembly/dt/default"
    rows = _seed_rows("reports/online/README.md", "| seed | eval success_once at 0 / 6,000 / 12,000 / 18,000 env steps", records)
    for seed, success, returns, stage, first, successes, share, wall in rows:
        run = records / f"seed{seed}"
        where = f"medium_long seed {seed}"
        evals, episodes, first5 = _assert_evals_and_rollouts(run, success, returns, successes, where)
        _assert_printed(_numbers(stage), [float(r["max_stage"]) for r in evals], f"{where} stage")
        step0 = float(evals[0]["return"])
        _assert_printed(_numbers(first), [first5, step0, first5 / step0], f"{where} first rollouts")
        _assert_printed(_numbers(share), [100 * sum(float(r["online_batch_share"]) for r in episodes) / len(episodes)], f"{where} online share")
        _assert_printed(_numbers(wall)[:1], [_summary(run)["wall_s"] / 60], f"{where} wall")


def test_online_readme_arm_noise_table_matches_its_records():
    """reports/online/README.md, "Arm-only rollout noise": each seed's evaluations, first rollouts
    against the step-0 evaluation, rollout successes, gain, and v2's deterministic dt of the seed
    ("—" where that run is not recorded)."""
    noisy = REPO / "reports/online/records/medium/nut_assembly/dt/set-a47b2ec284"
    reference = REPO / "reports/reference/records/medium/nut_assembly/dt/default"
    rows = _seed_rows("reports/online/README.md", "| seed | σ 0.05 on the arm: success_once at 0 / 3,000 / 6,000", noisy)
    for seed, success, returns, first, successes, gain, deterministic, wall in rows:
        run = noisy / f"seed{seed}"
        where = f"arm noise seed {seed}"
        evals, _, first5 = _assert_evals_and_rollouts(run, success, returns, successes, where)
        assert [int(r["episodes"]) for r in evals] == [20, 20, 100]
        _assert_printed(_numbers(first), [first5 / float(evals[0]["return"])], f"{where} first rollouts")
        _assert_printed(_numbers(gain), [float(evals[-1]["success_once"]) - float(evals[0]["success_once"])], f"{where} gain")
        _assert_printed(_numbers(wall)[:1], [_summary(run)["wall_s"] / 60], f"{where} wall")
        ends = _recorded_unless_dash(reference / f"seed{seed}", deterministic, f"seed {seed}, v2's dt run")
        if ends is None:
            continue
        values = [float(r["success_once"]) for r in ends] + [float(ends[-1]["success_once"]) - float(ends[0]["success_once"])]
        _assert_printed(_numbers(deterministic), values, f"seed {seed} v2 dt")


@pytest.mark.parametrize(
    ("method", "variant", "heading", "seed"),
    [
        ("sac", "default", "## SAC on lift", 0),
        ("her", "default", "## HER on lift", 0),
        ("maple", "default", "### MAPLE as MAPLE sets it up", 0),
        ("maple", "set-e1d56a50b6", "### MAPLE, the sum of its steps' rewards", 0),
        ("maple", "set-2c9d21d75c", "### MAPLE with its early exploration target", 0),
        ("maple", "set-4f7b2bf142", "### MAPLE with the semi-MDP reward (", 0),
        ("maple", "set-e4cf403e62", "### MAPLE with the semi-MDP reward at 10×", 0),
        ("maple", "set-e4cf403e62", "#### Seed 1", 1),
    ],
)
def test_credibility_readme_tables_match_their_records(method, variant, heading, seed):
    """reports/credibility/README.md, each credibility run's section: every evaluation of the run
    (env steps, success_once, return, max stage) and its wall."""
    run = REPO / f"reports/credibility/records/credibility/lift/{method}/{variant}/seed{seed}"
    lines = (REPO / "reports/credibility/README.md").read_text(encoding="utf-8").splitlines()
    section = lines[next(i for i, line in enumerate(lines) if line.startswith(heading)) :]
    header = "| env steps | success_once (20 episodes) |"
    rows = _rows(section, header)
    evals = _evals(run)
    assert [_numbers(r[0])[0] for r in rows] == [f"{int(e['env_steps']):,}" for e in evals]
    for column, key in ((1, "success_once"), (2, "return"), (3, "max_stage")):
        _assert_printed([r[column] for r in rows], [float(e[key]) for e in evals], f"credibility {method} {key}")
    assert {int(e["episodes"]) for e in evals} == {20}
    prose = itertools.takewhile(lambda line: not line.startswith("|"), section)  # up to the section's table
    assert f"wall {round(_summary(run)['wall_s']):,} s" in " ".join(prose)


def test_readme_reference_v2_sentence_matches_the_rendered_headline():
    """README.md, "v2, task by task": the Nut Assembly numbers are the committed headline's and
    detectable-effect rows', and every other row it names is the rendered headline's or claim's."""
    rows = _table("reports/reference/tables/headline_e2dt_vs_dt.md", "| Task — method |")
    row = next(r for r in rows if r[0] == "NutAsm — E²DT")
    seeds, means, iqm, poi, verdict_cell, gain_e2dt, gain_dt = row[1:]
    e2dt_seeds, dt_seeds = seeds.split(" / ")
    e2dt_mean, dt_mean = means.split(" / ")
    text = _flat("README.md")
    sentence = (
        f"Nut Assembly: E²DT ({e2dt_seeds} of 5 seeds) ends at {e2dt_mean} % against DT's {dt_mean} % ({dt_seeds} seeds), "
        f"an IQM difference of {iqm} points and P(E²DT > DT) = {poi}: {verdict_cell} here"
    )
    assert sentence in text, sentence
    assert f"Their online gains are {gain_e2dt} and {gain_dt} points" in text
    detectable = next(r for r in _table("reports/reference/tables/headline_detectable.md", "| Task — method |") if r[0] == "NutAsm — E²DT")
    assert f"the records could have detected {detectable[-1]} points at 80 % power" in text
    block = next(r for r in rows if r[0] == "BlockStack — E²DT")
    block_seeds, block_means = block[1].split(" / "), block[2].split(" / ")
    assert (
        f"Block Stack ({block_seeds[0]} E²DT seeds, {block_seeds[1]} DT): E²DT {block_means[0]} % against DT's {block_means[1]} %, "
        f"P(E²DT > DT) = {block[4]}: {block[5]} at these seeds (an IQM difference of {block[3]} points)"
    ) in text
    assert f"both lose success online on average (online gains {block[6]} and {block[7]} points)" in text
    claims = {r[0]: r for r in _table("reports/reference/tables/paper_claims.md", "| Claim (the paper's table, task: claim) |")}
    qo, do = (claims[f"Table III — NutAsm: E²DT > E²DT {a} (success %)"] for a in ("Quality-Only", "Diversity-Only"))
    assert qo[3] == do[3] == "5 / 5" and qo[-1] == do[-1] == "**not detected**"
    e2dt_qo, ours_qo = qo[2].split(" vs ")
    assert (
        f"Quality-Only ends at {ours_qo} % and Diversity-Only at {do[2].split(' vs ')[1]} % against E²DT's {e2dt_qo} % (P(E²DT > each) {qo[4]} and {do[4]}: not detected)"
    ) in text
    block_beta = next(r for r in rows if r[0] == "BlockStack — E²DT (is_exponent=0.5)")
    block_relo = claims["Table I — BlockStack: E²DT > ReLo (success %)"]
    assert block_beta[1] == block_relo[3] == "5 / 5" and block_relo[-1] == "**not detected**"
    assert f"E²DT at β = 0.5 ends at {block_beta[2].split(' / ')[0]} % (P(E²DT > DT) = {block_beta[4]}: DT beats it as well)" in text and block_beta[5] == "**DT beats E²DT**"
    assert f"ReLo at {block_relo[2].split(' vs ')[1]} % (E²DT > ReLo not detected, P = {block_relo[4]})" in text
    relo = claims["Table I — NutAsm: E²DT > ReLo (success %)"]
    assert relo[3] == "5 / 5" and relo[-1] == "**not detected**"
    assert f"ReLo ends at {relo[2].split(' vs ')[1]} % (P(E²DT > ReLo) {relo[4]}: not detected)" in text
    beta = next(r for r in rows if r[0] == "NutAsm — E²DT (is_exponent=0.5)")
    assert f"E²DT at β = 0.5 ({beta[1].split(' / ')[0]} of 5 seeds) ends at {beta[2].split(' / ')[0]} %, P(E²DT > DT) = {beta[4]};" in text
    for task in ("PickPlace", "DoorOpen"):
        task_beta = next(r for r in rows if r[0] == f"{task} — E²DT (is_exponent=0.5)")
        task_relo = claims[f"Table I — {task}: E²DT > ReLo (success %)"]
        her = claims[f"Table I — {task}: E²DT > HER† (success %)"]
        assert task_beta[1] == task_relo[3] == her[3] == "5 / 5", task
        assert task_beta[5] == "**no detectable difference**" and task_relo[-1] == "**not detected**", task
        assert (
            f"{TASK_WORDS[task]}: E²DT at β = 0.5 ends at {task_beta[2].split(' / ')[0]} % (P(E²DT > DT) = {task_beta[4]}: not detected), "
            f"ReLo at {task_relo[2].split(' vs ')[1]} % (E²DT > ReLo not detected, P = {task_relo[4]}) and HER† at {her[2].split(' vs ')[1]} %"
        ) in text, task


def test_readme_claims_table_is_the_rendered_summary():
    """README.md, "Which of the paper's claims reproduce": the table is the committed reports' claims
    merged (tools/claims_overview.py), and the sentences after it are their claims'."""
    header = "| Claims of | claims | reproduces |"
    assert _table("README.md", header) == _rows(overview([REPO / r for r in README_REPORTS]), header)
    claims = _table("reports/reference/tables/paper_claims.md", "| Claim (the paper's table, task: claim) |")
    reproducing = {r[0]: r for r in claims if r[-1] == "**reproduces**"}
    text = _flat("README.md")
    redundancy, diversity = "Table III — NutAsm: E²DT < DT (redundancy %)", "Table III — NutAsm: E²DT > E²DT Quality-Only (diversity)"
    her = "Table I — NutAsm: E²DT > HER† (success %)"
    # E²DT > HER† on the other Table I tasks, named after Nut Assembly's: "likewise on Block Stack (30.4 against 0.0 %)"
    her_others = {k: TASK_WORDS[k.split(" — ")[1].split(":")[0]] for k in reproducing if k.endswith("E²DT > HER† (success %)") and k != her}
    # issue 32's baselines on Table I: "E²DT > SynthER (30.4 against 0.0 %, 2 seeds), MAPLE (...) and SkillTree (...) reproduce as well"
    baselines = [k for k in reproducing if k.startswith("Table I — BlockStack: ") and "HER†" not in k]
    assert sorted(reproducing) == sorted([redundancy, diversity, her, *her_others, *baselines]), sorted(reproducing)
    if baselines:
        named = [f"{k.split('E²DT > ')[1].split(' (')[0]} ({reproducing[k][2].replace(' vs ', ' against ')} %, {reproducing[k][3].split(' / ')[1]} seeds)" for k in baselines]
        assert f"On Block Stack, where issue 32's baselines have begun, E²DT > {', '.join(named[:-1])} and {named[-1]} reproduce as well" in text, named
    named = [f"{task} ({reproducing[k][2].replace(' vs ', ' against ')} %)" for k, task in her_others.items()]
    likewise = " and ".join([", ".join(named[:-1]), named[-1]] if len(named) > 1 else named)
    assert f"E²DT > HER† likewise on {likewise}" in text, likewise
    ours = [reproducing[k][2].split(" vs ") for k in (redundancy, diversity, her)]
    assert f"(E²DT's selected windows {ours[0][0]} % redundant against uniform replay's {ours[0][1]} %)" in text
    assert f"(diversity {ours[1][0]} against Quality-Only's {ours[1][1]})" in text
    assert f"E²DT > HER† on Nut Assembly ({ours[2][0]} against {ours[2][1]} %;" in text
    assert not any(r[-1] == "**reproduces**" for r in claims if r[0].startswith("Table III") and "(success %)" in r[0])  # "none of Table III's success orderings"
    assert "none of Table III's success orderings reproduces" in text
    central = next(r for r in claims if r[0] == "Table I — NutAsm: E²DT > DT (success %)")
    assert central[-1] == "**not detected**" and "E²DT > DT on Nut Assembly, is not detected" in text
    block = next(r for r in claims if r[0] == "Table I — BlockStack: E²DT > DT (success %)")
    side = block[3].split(" / ")
    assert side[0] == side[1], side  # the sentence says "N seeds a side"
    assert block[-1] == "**reversed**" and f"On Block Stack, E²DT > DT is reversed ({block[2].replace(' vs ', ' against ')} %, P = {block[4]}, {side[0]} seeds a side)" in text
    twins = {r[0]: r for r in _table("reports/sim_twin/tables/paper_claims.md", "| Claim (the paper's table, task: claim) |") if r[0].startswith("Table II")}
    shelf = twins["Table II — High-Shelf (sim twin): E²DT > DT (success %)"]
    assert shelf[-1] == "**reversed**" and f"reversed on High-Shelf ({shelf[2]} %, P = {shelf[4]})" in text
    others = [twins[f"Table II — {t} (sim twin): E²DT > DT (success %)"][-1] for t in ("Stacking", "Target Grasp")]
    assert others == ["**not detected**"] * 2 and "not detected on Stacking and Target Grasp" in text
    figure = {r[0]: r for r in _table("reports/maniskill/tables/paper_claims.md", "| Claim (the paper's table, task: claim) |")}
    faucet = figure["ManiSkill figure — TurnFaucet (on rotate_valve): E²DT > DT (success %)"]
    assert faucet[-1] == "**reversed**" and faucet[3] == "5 / 5"
    assert f"E²DT > DT is reversed on TurnFaucet, judged on its stand-in rotate_valve ({faucet[2]} %, P = {faucet[4]})" in text
    rest = [figure[f"ManiSkill figure — {t}: E²DT > DT (success %)"] for t in ("PickCube", "StackCube")]
    assert [(r[3], r[-1]) for r in rest] == [("5 / 5", "**not detected**")] * 2  # "5 seeds a side"
    assert "not detected on PickCube and StackCube" in text
