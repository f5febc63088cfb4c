"""A report compares runs of one protocol (harness/report/protocol_check.py): runs of one task
recorded under different budget fields (a calibration between them) are one line, exit 2, and
nothing is written; fields a record predates are not compared; `harness plan` leaves such runs
out and says how many."""

from __future__ import annotations

import json

from harness.cli import main
from harness.plan.arms import PRIOR, arm
from harness.plan.records import arm_records
from harness.protocol.budget import get_budget
from tests.cli_helpers import harness_in_process
from tests.test_report_helpers import write_run

CURVE = (0.1, 0.2, 0.3)


def test_a_report_refuses_to_pool_runs_of_one_task_recorded_under_other_budget_fields(tmp_path, capsys):
    results, out = tmp_path / "results", tmp_path / "reports"
    write_run(results, "dt", "nut_assembly", 0, CURVE, budget_fields={"dataset_episodes": 100, "offline_steps": 8000})
    write_run(results, "dt", "nut_assembly", 1, CURVE)  # a record predating the fields: not compared
    write_run(results, "e2dt", "nut_assembly", 0, CURVE, budget_fields={"dataset_episodes": 200, "offline_steps": 8000})
    write_run(results, "dt", "lift", 0, CURVE, budget_fields={"dataset_episodes": 5})  # another task: its own protocol
    proc = harness_in_process(capsys, "report", "--results", str(results), "--out", str(out), "--reps", "50")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "nut_assembly: runs quick/nut_assembly/dt/default/seed0 and quick/nut_assembly/e2dt/default/seed0" in lines[0]
    assert "(dataset_episodes 100 vs 200)" in lines[0] and "separate results folders" in lines[0]
    assert not out.exists()

    same = tmp_path / "same"
    for seed in (0, 1):
        write_run(same, "dt", "nut_assembly", seed, CURVE, budget_fields={"dataset_episodes": 100})
        write_run(same, "e2dt", "nut_assembly", seed, CURVE, budget_fields={"dataset_episodes": 100, "final_eval_episodes": None})
    write_run(same, "dt", "lift", 0, CURVE, budget_fields={"dataset_episodes": 5})
    proc = harness_in_process(capsys, "report", "--results", str(same), "--out", str(out), "--reps", "50")
    assert proc.returncode == 0, proc.stderr
    assert (out / "index.md").exists()


def _plan_run(root, seed: int, fields: dict) -> None:
    write_run(root, "dt", "nut_assembly", seed, CURVE, budget="medium", points=(0, 3000, 6000), budget_fields=fields)


def test_the_plan_uses_only_runs_recorded_under_the_tasks_budget_fields_today(tmp_path):
    medium = get_budget("medium").to_dict()
    protocols = {"nut_assembly": medium}
    for seed in (0, 1, 2):
        _plan_run(tmp_path, seed, medium | {"dataset_episodes": 200})  # e.g. recorded before a calibration changed
    found = arm_records([tmp_path], "medium", ["dt"], ["nut_assembly"], protocols)[("dt", "nut_assembly")]
    assert found.variance_runs == [] and found.other_protocol == 3
    said = arm("dt", "nut_assembly", found, "medium")
    assert said.model == PRIOR and "(no finished runs under today's budget fields; 3 under other fields left out at medium)" in said.said

    for seed in (3, 4):
        _plan_run(tmp_path, seed, medium)
    found = arm_records([tmp_path], "medium", ["dt"], ["nut_assembly"], protocols)[("dt", "nut_assembly")]
    assert [r.seed for r in found.variance_runs] == [3, 4] and found.other_protocol == 3
    assert json.loads((tmp_path / "medium/nut_assembly/dt/default/seed3/config.json").read_text())["budget"]["dataset_episodes"] == medium["dataset_episodes"]


def test_the_plan_uses_runs_whose_only_other_field_is_the_final_evaluations_episodes(tmp_path):
    # the plan chooses final_eval_episodes: runs recorded with another count still estimate the
    # variances (the two-level model takes each run's own episode count) and the run profile
    medium = get_budget("medium").to_dict()
    for seed in (0, 1):
        _plan_run(tmp_path, seed, medium | {"final_eval_episodes": None})
    powered = {"nut_assembly": medium | {"final_eval_episodes": 100}}
    found = arm_records([tmp_path], "medium", ["dt"], ["nut_assembly"], powered)[("dt", "nut_assembly")]
    assert [r.seed for r in found.variance_runs] == [0, 1] and found.other_protocol == 0


def test_the_plan_command_reads_the_tasks_calibrated_budget(tmp_path, capsys, monkeypatch):
    from harness.registry import get_task

    task = get_task("nut_assembly")
    monkeypatch.setattr(type(task), "budget_overrides", {"medium": {"dataset_episodes": 200}})
    calibrated = get_budget("medium", task).to_dict()
    for seed in (0, 1):
        _plan_run(tmp_path, seed, calibrated)
    _plan_run(tmp_path, 2, get_budget("medium").to_dict())  # the uncalibrated profile: another protocol now
    main(["plan", "--method", "dt,e2dt", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--records", str(tmp_path)])
    out = capsys.readouterr().out
    assert "dt on nut_assembly: mean 30.0%" in out and "2 seeds" in out, out
