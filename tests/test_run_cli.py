"""End to end through the CLI on a real robosuite task: run, skip when done, kill -9 and resume."""

import json

import pandas as pd
import pytest

from tests.cli_helpers import harness
from tests.crash_helpers import killable_harness

FOLDER = ("smoke", "lift", "bc", "default", "seed0")


def _args(results, data):
    return ("run", "--method", "bc", "--task", "lift", "--budget", "smoke", "--results", str(results), "--data-dir", str(data))


@pytest.fixture(scope="module")
def lift_run(tmp_path_factory):
    """One uninterrupted bc run on lift (it also makes the smoke dataset the other tests share)."""
    root = tmp_path_factory.mktemp("run_cli")
    results, data = root / "results", root / "data"
    proc = harness(*_args(results, data))
    return results, data, proc


def test_bc_on_lift_smoke_end_to_end(lift_run):
    results, data, proc = lift_run
    assert proc.returncode == 0, proc.stderr + proc.stdout
    folder = results.joinpath(*FOLDER)
    assert str(folder) in proc.stdout.replace("\n", "") or "seed0" in proc.stdout
    evals = pd.read_csv(folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]
    assert evals["length"].eq(40).all()
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["final_success_once"] == evals["success_once"].iloc[-1] and summary["evaluations"] == 3
    status = json.loads((folder / "status.json").read_text())
    assert status["state"] == "done" and "harness run" in status["command"]
    again = harness(*_args(results, data))
    assert again.returncode == 0 and "skipped" in again.stdout


def test_dry_run_lists_jobs_and_their_state(tmp_path):
    proc = harness("run", "--method", "bc", "--task", "lift", "--seeds", "0-2", "--budget", "smoke", "--results", str(tmp_path / "r"), "--dry-run")
    assert proc.returncode == 0, proc.stderr
    for seed in range(3):
        assert f"smoke/lift/bc/default/seed{seed}" in proc.stdout
    assert proc.stdout.count("new") == 3
    assert not (tmp_path / "r").exists()


def test_kill_9_mid_run_resumes_to_the_records_of_an_uninterrupted_run(lift_run, tmp_path):
    reference, data, _ = lift_run
    results = tmp_path / "results"
    folder = results.joinpath(*FOLDER)
    env = {"HARNESS_CHECKPOINT_EVERY_S": "0"}
    killed = killable_harness(*_args(results, data), kill="evaluation:2", env=env)  # after the row at env step 40, before its checkpoint
    assert killed.returncode == -9, killed.stderr
    assert not (folder / "summary.json").exists()
    resumed = harness(*_args(results, data), env=env)
    assert resumed.returncode == 0, resumed.stderr
    status = json.loads((folder / "status.json").read_text())
    assert status["state"] == "done" and len(status["resumed_at"]) == 1
    for name, timing in (("eval", ["wall_s", "eval_wall_s"]), ("train", ["wall_s"])):
        expected = pd.read_csv(reference.joinpath(*FOLDER) / f"{name}.csv").drop(columns=timing)
        pd.testing.assert_frame_equal(expected, pd.read_csv(folder / f"{name}.csv").drop(columns=timing), obj=f"{name}.csv")
