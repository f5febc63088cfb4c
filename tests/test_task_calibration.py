"""A task's calibration of a budget profile (`Task.budget_overrides`, harness/protocol/budget.py
`Budget.for_task`): its runs, logs and records get the calibrated fields, bad calibrations are one
line, and a run recorded under other budget fields is refused rather than skipped or resumed."""

from __future__ import annotations

import json

import pytest

from harness.errors import UserError
from harness.logs.cache import LogsSpec
from harness.protocol.budget import CALIBRATED_FIELDS, get_budget
from harness.protocol.device_options import DeviceOptions
from harness.protocol.spec import RunSpec
from harness.registry import get_task, task_names
from harness.runner import check_resumes, run_one


@pytest.fixture
def calibrate(monkeypatch):
    """Give toy_reach's class a calibration for the test's duration."""
    task = get_task("toy_reach")

    def set_overrides(overrides):
        monkeypatch.setattr(type(task), "budget_overrides", overrides)
        return task

    return set_overrides


def test_the_calibrated_fields_replace_the_profiles_and_nothing_else(calibrate):
    smoke = get_budget("smoke")
    task = calibrate({"smoke": {"offline_steps": 30, "dataset_episodes": 3, "horizon": 25}, "quick": {"offline_steps": 7}})
    budget = get_budget("smoke", task)
    assert (budget.offline_steps, budget.dataset_episodes, budget.horizon_for(task.name, task.default_horizon)) == (30, 3, 25)
    assert {k: v for k, v in budget.to_dict().items() if k not in ("offline_steps", "dataset_episodes", "horizon")} == {
        k: v for k, v in smoke.to_dict().items() if k not in ("offline_steps", "dataset_episodes", "horizon")
    }
    assert budget.for_task(task) == budget  # applying it twice changes nothing
    assert get_budget("medium", task) == get_budget("medium")  # a profile the task does not calibrate
    assert LogsSpec.from_budget(task, smoke) == LogsSpec.from_budget(task, budget)  # the logs follow the calibration either way
    assert LogsSpec.from_budget(task, smoke).episodes == 3


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"online_steps": 10}, "cannot be calibrated per task (valid: " + ", ".join(CALIBRATED_FIELDS) + ")"),
        ({"horizon": 0}, "horizon 0 is not an int >= 1"),
        ({"horizon": "long"}, "horizon 'long' is not an int >= 1"),
        ({"dataset_mix": {"expert": 0.5}}, "dataset_mix fractions sum to 0.5, expected 1"),
        ({"dataset_episodes": 0}, "dataset_episodes must be >= 1"),
    ],
)
def test_a_bad_calibration_is_one_line_naming_the_task_and_profile(calibrate, overrides, message):
    task = calibrate({"smoke": overrides})
    with pytest.raises(UserError) as error:
        get_budget("smoke", task)
    line = str(error.value)
    assert "\n" not in line and line.startswith("task 'toy_reach''s budget_overrides for 'smoke'") and message in line


def test_every_registered_calibration_is_valid():
    for name in task_names():
        task = get_task(name)
        for profile in task.budget_overrides:
            get_budget(profile, task)  # raises on an unknown profile or a bad field


def test_a_calibrated_run_records_its_budget_and_a_changed_calibration_refuses_the_old_run(calibrate, tmp_path):
    results, data = tmp_path / "results", tmp_path / "data"
    spec = RunSpec("bc", "toy_reach", 0, "smoke")
    calibrate({"smoke": {"offline_steps": 30, "dataset_episodes": 3}})
    outcome = run_one(spec, results, data, device="cpu", show_progress=False)
    assert outcome.state == "done"
    recorded = json.loads((outcome.folder / "config.json").read_text())
    assert (recorded["budget"]["offline_steps"], recorded["budget"]["dataset_episodes"], recorded["dataset"]["episodes"]) == (30, 3, 3)
    assert run_one(spec, results, data, device="cpu", show_progress=False).state == "skipped"  # same calibration: done

    calibrate({})  # the calibration is removed: the finished run no longer stands for this protocol
    for attempt in (lambda: run_one(spec, results, data, device="cpu", show_progress=False), lambda: check_resumes([spec], results, "cpu", DeviceOptions())):
        with pytest.raises(UserError) as error:
            attempt()
        line = str(error.value)
        assert "\n" not in line and f"run {spec.run_id} was recorded under other 'smoke' budget fields" in line
        assert "dataset_episodes 3 recorded, 4 now" in line and "offline_steps 30 recorded, 20 now" in line
