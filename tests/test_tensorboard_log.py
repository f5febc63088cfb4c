"""Every method's run writes TensorBoard scalars from the harness side: a smoke run of dt, e2dt
and bc leaves event files whose eval/success_once equals eval.csv's, read back with
tensorboard's own event reader."""

from __future__ import annotations

import csv

import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from harness.protocol.spec import RunSpec
from harness.records.tensorboard_log import event_dir
from harness.runner import run_one


@pytest.mark.parametrize("method", ["dt", "e2dt", "bc"])
def test_smoke_run_writes_eval_train_and_time_scalars(method, tmp_path):
    outcome = run_one(RunSpec(method, "toy_reach", 0, "smoke"), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)
    events = EventAccumulator(str(event_dir(outcome.folder)))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    with (outcome.folder / "eval.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    success = events.Scalars("eval/success_once")
    assert [e.step for e in success] == [int(r["env_steps"]) for r in rows] == [0, 40, 80]
    assert [e.value for e in success] == pytest.approx([float(r["success_once"]) for r in rows])
    assert {"eval/return", "time/wall_s", "time/env_steps"} <= tags
    assert any(t.startswith("train/") for t in tags)
    if method == "e2dt":
        assert any(t.startswith("selection/") for t in tags)
