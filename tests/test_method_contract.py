"""The contract every registered method keeps, checked for each name `method_names()` returns (so a
new baseline is covered by registering it): a smoke run on the toy task end to end with the
protocol's records, a crash-and-resume that ends with the records of an uninterrupted run, and a
bad `--set` rejected before anything is written."""

import json
import sys

import pandas as pd
import pytest

from harness.protocol.spec import RunSpec
from harness.records.store import PARTIAL, RunStore
from harness.registry import method_names
from harness.runner import run_one
from tests.crash_helpers import killed_after_evaluation

TIMINGS = ("wall_s", "eval_wall_s", "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s", "diffusion_s", "sample_s")
METHODS = method_names()


@pytest.fixture(autouse=True)
def _toy_task_with_goal_view(monkeypatch):
    """One torch thread, and the toy task's goal view for goal-conditioned methods (HER) and
    primitive view for primitive-based methods (MAPLE)."""
    from tests.toy_task import ToyReachTask, toy_goal_view, toy_primitive_view

    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    monkeypatch.setattr(ToyReachTask, "goal_view", toy_goal_view)
    monkeypatch.setattr(ToyReachTask, "primitive_view", toy_primitive_view)


def _run(method, results, data_dir, **kw):
    return run_one(RunSpec(method, "toy_reach", 0, "smoke"), results, data_dir, device="cpu", show_progress=False, **kw)


def _records(folder):
    out = {}
    for name in ("eval", "train", "selection"):
        path = folder / f"{name}.csv"
        if path.exists():
            frame = pd.read_csv(path, keep_default_na=False)
            out[name] = frame.drop(columns=[c for c in TIMINGS if c in frame]).reset_index(drop=True)
    return out


@pytest.mark.parametrize("method", METHODS)
def test_smoke_run_writes_the_protocol_records_and_resumes_after_a_crash(method, tmp_path, monkeypatch):
    data_dir = tmp_path / "data"
    reference = _run(method, tmp_path / "reference", data_dir)
    assert reference.state == "done"
    for name in ("spec.json", "config.json", "eval.csv", "train.csv", "summary.json", "log.txt"):
        assert (reference.folder / name).is_file(), name
    evals = pd.read_csv(reference.folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]  # smoke: eval every 40 of 80 online env steps
    assert {"success_once", "success_at_end", "return"} <= set(evals.columns)
    assert len(pd.read_csv(reference.folder / "train.csv")) > 0
    summary = json.loads((reference.folder / "summary.json").read_text())
    assert summary["final_success_once"] == evals["success_once"].iloc[-1]

    results = tmp_path / "results"
    with killed_after_evaluation(monkeypatch, 2):  # dies right after the evaluation at env step 40
        _run(method, results, data_dir, checkpoint_every_s=0.0)
    folder = RunStore(results).folder(RunSpec(method, "toy_reach", 0, "smoke"))
    assert folder.state() == PARTIAL
    resumed = _run(method, results, data_dir, checkpoint_every_s=0.0)
    assert resumed.state == "done" and len(folder.status()["resumed_at"]) == 1
    expected, got = _records(reference.folder), _records(resumed.folder)
    assert expected.keys() == got.keys()
    for name in expected:
        pd.testing.assert_frame_equal(expected[name], got[name], obj=f"{method} {name}.csv")


@pytest.mark.parametrize("method", METHODS)
def test_a_bad_set_is_rejected_in_preflight(method, tmp_path, monkeypatch, capsys):
    from harness.cli import main

    results = tmp_path / "results"
    argv = ["harness", "run", "--method", method, "--task", "toy_reach", "--budget", "smoke", "--results", str(results), "--data-dir", str(tmp_path / "data"), "--set", "no_such_key=1"]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "no_such_key" in err and "valid:" in err
    assert not results.exists() and not (tmp_path / "data").exists()
