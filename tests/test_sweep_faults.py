"""Sweeps under restarts and kills (issue 13, items 12 and 13): a restarted study never repeats
a finished trial, workers die with their parent, and a worker killed mid-trial leaves its trial
and its run folder failed, with why."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import typer
from optuna.trial import TrialState
from typer.testing import CliRunner

from harness.records.store import RunFolder
from harness.sweep.cli import sweep_command
from harness.sweep.study import open_storage

REPO = Path(__file__).resolve().parents[1]
STUDY = "bc_smoke_test-toy_reach-smoke-tpe"


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


def _sweep_app() -> typer.Typer:
    app = typer.Typer()
    app.command("sweep")(sweep_command)
    app.command("noop")(lambda: None)
    return app


def _study(results: Path) -> optuna.Study:
    return optuna.load_study(study_name=STUDY, storage=open_storage(str(results / "sweeps" / f"{STUDY}.log")))


def wait_for(predicate, what, timeout=180):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.1)


def test_a_restarted_study_never_repeats_a_finished_trial(tmp_path, data_dir):
    """Item 12: `--trials 1` then `--trials 2` on the same journal gives two different trials
    (each launch seeds its samplers afresh); a slot whose params equal a finished trial's is
    skipped (FAIL, duplicate_of) and replaced, so the study still ends with distinct trials."""
    results = tmp_path / "r"
    base = ["sweep", "--space", "bc_smoke_test", "--seeds-per-trial", "1", "--results", str(results), "--data-dir", str(data_dir), "--device", "cpu", "--workers", "1"]
    for trials in (1, 2):
        ran = CliRunner().invoke(_sweep_app(), base + ["--trials", str(trials)])
        assert ran.exit_code == 0, ran.output
    study = _study(results)
    complete = study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
    assert len(complete) == 2 and len(study.trials) == 2
    assert complete[0].params != complete[1].params
    assert complete[0].user_attrs["run_ids"] != complete[1].user_attrs["run_ids"]
    assert study.user_attrs["launches"] == 2

    study.enqueue_trial(complete[0].params)  # a sampler that repeats trial 0 exactly
    ran = CliRunner().invoke(_sweep_app(), base + ["--trials", "3"])
    assert ran.exit_code == 0, ran.output
    study = _study(results)
    finished = study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
    assert len(finished) == 3 and len({json.dumps(t.params, sort_keys=True) for t in finished}) == 3
    (duplicate,) = study.get_trials(states=(TrialState.FAIL,))
    assert duplicate.user_attrs["duplicate_of"] == complete[0].number
    assert "same parameters as finished trial" in duplicate.user_attrs["fail_reason"]
    assert "run_ids" not in duplicate.user_attrs  # nothing was run for it


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def test_a_worker_dies_with_its_parent(tmp_path):
    """Item 12: a sweep worker (die_with_parent, as `python -m harness.sweep.study` calls it)
    does not outlive a `kill -9` of the process that started it."""
    child_code = "import os, sys, time; from harness.sweep.study import die_with_parent; die_with_parent(os.getppid()); print(os.getpid(), flush=True); time.sleep(300)"
    parent_code = f"import subprocess, sys; c = subprocess.Popen([sys.executable, '-c', {child_code!r}]); c.wait()"
    parent = subprocess.Popen([sys.executable, "-c", parent_code], cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)), stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert _alive(child)
        parent.kill()
        parent.wait(30)
        wait_for(lambda: not _alive(child), "the orphaned worker to exit", timeout=60)
    finally:
        if parent.poll() is None:
            parent.kill()


def test_a_worker_killed_mid_trial_leaves_its_trial_and_run_failed_with_why(tmp_path):
    """Item 13: `kill -9` of one of two sweep workers mid-run: the parent ends with that trial
    FAIL (reason: its worker died), says 1 failed trial, and the run folder the worker left
    `running` is marked failed with the same reason (it resumes from its checkpoint later)."""
    results, data = tmp_path / "r", tmp_path / "data"
    env = os.environ | {"PYTHONPATH": str(REPO), "HARNESS_QUIET": "1", "HARNESS_IMPORTS": "tests.toy_task", "TOY_STEP_SLEEP_S": "0.02"}
    args = ["--space", "bc_smoke_test", "--trials", "2", "--seeds-per-trial", "1", "--workers", "2", "--results", str(results), "--data-dir", str(data), "--device", "cpu"]
    parent = subprocess.Popen([sys.executable, "-m", "harness.cli", "sweep", *args], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        journal = results / "sweeps" / f"{STUDY}.log"
        wait_for(journal.exists, "the study journal")
        study = optuna.load_study(study_name=STUDY, storage=open_storage(str(journal)))

        def running_run():
            for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
                for run_id in t.user_attrs.get("run_ids", []):
                    if RunFolder(results / run_id).status().get("state") == "running":
                        return t, RunFolder(results / run_id)
            return None

        wait_for(lambda: running_run() is not None or parent.poll() is not None, "a trial's run to be running")
        assert parent.poll() is None, parent.communicate()
        trial, folder = running_run()
        os.kill(trial.user_attrs["worker"]["pid"], signal.SIGKILL)
        out, err = parent.communicate(timeout=300)
    finally:
        if parent.poll() is None:
            parent.kill()
    assert parent.returncode == 1, out + err
    assert "1/2 trials finished" in out and "(1 failed trial(s) in the study" in out, out + err
    killed = optuna.load_study(study_name=STUDY, storage=open_storage(str(journal))).trials[trial.number]
    assert killed.state == TrialState.FAIL
    assert "its worker process died mid-trial" in killed.user_attrs["fail_reason"]
    status = folder.status()
    assert status["state"] == "failed" and status["reason"].startswith("killed: its worker process died mid-trial"), status
