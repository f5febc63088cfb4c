"""The early_stop quality level is a near-miss on every robosuite task: its episodes reach a
critical stage, stop there, fail, and end after a short dwell (the logs' failures-in-critical-phases the paper's selection
is about). Real logs through the same code path as `harness data`, at each task's own (quick)
horizon, two episodes per task."""

from __future__ import annotations

import os

import numpy as np
import pytest

from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.protocol.budget import get_budget
from harness.protocol.quality_levels import EARLY_STOP_DWELL
from harness.registry import get_task

if os.environ.get("CI") != "true":
    pytest.importorskip("robosuite")

ROBOSUITE_TASKS = ("lift", "block_stack", "nut_assembly", "door_open", "pick_place")


@pytest.mark.parametrize("name", ROBOSUITE_TASKS)
def test_early_stop_episodes_stop_in_a_critical_stage_and_fail(tmp_path, name):
    task = get_task(name)
    quick = get_budget("quick")
    spec = LogsSpec(task=name, episodes=2, mix=(("early_stop", 1.0),), seed=0, horizon=quick.horizon_for(name, task.default_horizon))
    dataset = load_or_make_logs(task, spec, tmp_path)
    last_stage = len(task.stage_names) - 1
    for episode in dataset.trajectories:
        assert episode.quality == "early_stop"
        assert not episode.successes.any(), f"{name}: an early_stop episode succeeded"
        reached = int(episode.stages.max())
        assert 1 <= reached < last_stage, f"{name}: the episode never reached a critical stage (furthest {reached})"
        # the stop: from some step on the arm does not move (zero motion command, gripper held)
        moving = np.flatnonzero(np.any(episode.actions[:, :-1] != 0.0, axis=1))
        first = int(moving[-1]) + 1 if moving.size else 0
        assert 0 < first < len(episode), f"{name}: the arm never stopped"
        assert np.all(episode.actions[first:, -1] == episode.actions[first, -1])  # the gripper command is held
        assert int(episode.stages[first - 1]) >= 1  # it stopped on reaching a stage past the first
        assert len(episode) == first + EARLY_STOP_DWELL  # and the logged episode ends after the dwell
