"""A killed e2dt run resumes from its last checkpoint and ends with the same eval, train and
selection records as an uninterrupted run (mirrors tests/test_store.py's bc crash test)."""

import pandas as pd
import pytest

from harness.protocol.spec import RunSpec
from harness.records.store import PARTIAL, RunStore
from harness.runner import run_one
from tests.crash_helpers import killed_after_evaluation

TIMING_COLUMNS = ["wall_s", "eval_wall_s", "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s"]


def _run(method, results, data_dir, **kw):
    return run_one(RunSpec(method, "toy_reach", 0, "smoke"), results, data_dir, device="cpu", show_progress=False, **kw)


def _records(folder, name):
    frame = pd.read_csv(folder / f"{name}.csv")
    return frame.drop(columns=[c for c in TIMING_COLUMNS if c in frame.columns])


@pytest.mark.parametrize("method, crash_at", [("e2dt", 2), ("e2dt", 1), ("relo", 2)])
def test_resume_after_crash_gives_identical_records(method, crash_at, tmp_path, data_dir, monkeypatch):
    """crash_at=1: killed right after pretraining's evaluation (resumes from the last pretraining
    checkpoint); crash_at=2: after the first online episode's evaluation."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    reference = _run(method, tmp_path / "reference", data_dir)
    assert reference.state == "done"

    results = tmp_path / "results"
    with killed_after_evaluation(monkeypatch, crash_at):  # after this evaluation, before its checkpoint
        _run(method, results, data_dir, checkpoint_every_s=0.0)
    folder = RunStore(results).folder(RunSpec(method, "toy_reach", 0, "smoke"))
    assert folder.state() == PARTIAL and folder.status()["state"] == "failed"
    resumed = _run(method, results, data_dir, checkpoint_every_s=0.0)
    assert resumed.state == "done" and len(folder.status()["resumed_at"]) == 1
    for name in ("eval", "train", "selection"):
        pd.testing.assert_frame_equal(_records(reference.folder, name), _records(resumed.folder, name))
