import json

import pandas as pd
import pytest

from harness.errors import UserError
from harness.protocol.spec import RunSpec
from harness.records.atomic_files import write_json_atomic
from harness.records.csv_log import CsvLog
from harness.records.store import DONE, NEW, PARTIAL, RunFolder, RunStore
from harness.runner import run_one
from tests.crash_helpers import killed_after_evaluation


def test_atomic_json_leaves_no_temp_files(tmp_path):
    target = tmp_path / "a" / "x.json"
    write_json_atomic(target, {"a": 1})
    write_json_atomic(target, {"a": 2})
    assert json.loads(target.read_text()) == {"a": 2}
    assert [p.name for p in target.parent.iterdir()] == ["x.json"]


def test_atomic_json_failure_keeps_old_file(tmp_path):
    target = tmp_path / "x.json"
    write_json_atomic(target, {"a": 1})
    with pytest.raises(TypeError):
        write_json_atomic(target, {"a": object.__new__(type("Unserialisable", (), {"__str__": None}))})
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


def test_csv_log_truncate_and_reopen(tmp_path):
    log = CsvLog(tmp_path / "t.csv")
    for i in range(5):
        log.append({"step": i, "loss": i * 0.5})
    log.truncate(2)
    again = CsvLog(tmp_path / "t.csv")
    assert again.rows == 2 and again.columns == ["step", "loss"]
    assert list(pd.read_csv(tmp_path / "t.csv")["step"]) == [0, 1]


def test_checkpoint_falls_back_to_backup(tmp_path):
    folder = RunFolder(tmp_path / "run")
    folder.save_checkpoint({"n": 1})
    folder.save_checkpoint({"n": 2})
    assert folder.load_checkpoint() == {"n": 2}
    folder.last_checkpoint.write_bytes(b"damaged")
    assert folder.load_checkpoint() == {"n": 1}


def _run(results, data_dir, seed=0, **kw):
    return run_one(RunSpec("bc", "toy_reach", seed, "smoke"), results, data_dir, device="cpu", show_progress=False, **kw)


def test_run_writes_complete_record_and_skips_when_done(results_dir, data_dir):
    outcome = _run(results_dir, data_dir)
    assert outcome.state == "done"
    folder = RunStore(results_dir).folder(RunSpec("bc", "toy_reach", 0, "smoke"))
    assert folder.state() == DONE
    for name in ("spec.json", "config.json", "status.json", "eval.csv", "train.csv", "summary.json", "log.txt"):
        assert (folder.path / name).exists(), name
    status = folder.status()
    assert status["state"] == "done" and status["git_commit"] and status["command"]
    evals = pd.read_csv(folder.csv("eval"))
    assert list(evals["env_steps"]) == [0, 40, 80]
    assert set(evals.columns) >= {"success_once", "success_at_end", "return", "length", "wall_s"}
    summary = json.loads(folder.summary_file.read_text())
    assert summary["final_success_once"] == evals["success_once"].iloc[-1]
    again = _run(results_dir, data_dir)
    assert again.state == "skipped"


def test_resume_after_crash_gives_identical_records(results_dir, data_dir, tmp_path, monkeypatch):
    reference = _run(tmp_path / "reference", data_dir)
    assert reference.state == "done"

    with killed_after_evaluation(monkeypatch, 2):  # after the second evaluation, before its checkpoint
        _run(results_dir, data_dir, checkpoint_every_s=0.0)
    folder = RunStore(results_dir).folder(RunSpec("bc", "toy_reach", 0, "smoke"))
    assert folder.state() == PARTIAL and folder.status()["state"] == "failed"
    assert "simulated kill" in folder.status()["reason"]
    resumed = _run(results_dir, data_dir, checkpoint_every_s=0.0)
    assert resumed.state == "done"
    ref = pd.read_csv(reference.folder / "eval.csv").drop(columns=["wall_s", "eval_wall_s"])
    got = pd.read_csv(resumed.folder / "eval.csv").drop(columns=["wall_s", "eval_wall_s"])
    pd.testing.assert_frame_equal(ref, got)
    ref_train = pd.read_csv(reference.folder / "train.csv").drop(columns=["wall_s"])
    got_train = pd.read_csv(resumed.folder / "train.csv").drop(columns=["wall_s"])
    pd.testing.assert_frame_equal(ref_train, got_train)
    assert len(folder.status()["resumed_at"]) == 1


def test_same_seed_same_records_different_seed_differs(tmp_path, data_dir):
    a = pd.read_csv(_run(tmp_path / "a", data_dir, seed=1).folder / "train.csv")
    b = pd.read_csv(_run(tmp_path / "b", data_dir, seed=1).folder / "train.csv")
    c = pd.read_csv(_run(tmp_path / "c", data_dir, seed=2).folder / "train.csv")
    pd.testing.assert_series_equal(a["loss"], b["loss"])
    assert not a["loss"].equals(c["loss"])


def test_user_errors_write_nothing(results_dir, data_dir):
    with pytest.raises(UserError, match="unknown method 'nope'"):
        run_one(RunSpec("nope", "toy_reach", 0, "smoke"), results_dir, data_dir)
    with pytest.raises(UserError, match="unknown task 'nope'.*valid:.*toy_reach"):
        run_one(RunSpec("bc", "nope", 0, "smoke"), results_dir, data_dir)
    with pytest.raises(UserError, match="unknown budget"):
        run_one(RunSpec("bc", "toy_reach", 0, "galactic"), results_dir, data_dir)
    assert not results_dir.exists()
    assert RunStore(results_dir).folder(RunSpec("bc", "toy_reach", 0, "smoke")).state() == NEW
