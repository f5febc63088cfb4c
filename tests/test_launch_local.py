"""The local process-pool launcher: jobs in parallel, a failing job does not stop the others,
finished runs are skipped, Ctrl-C leaves partial runs resumable."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.launch import launch_jobs
from harness.protocol.spec import RunSpec
from harness.records.store import DONE, PARTIAL, RunStore

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


def test_pool_runs_jobs_in_parallel_and_survives_a_failing_job(results_dir, data_dir):
    good = [RunSpec("bc", "toy_reach", seed, "smoke") for seed in (0, 1)]
    bad = RunSpec("bc", "toy_reach_faulty", 0, "smoke")  # the env raises in train()
    outcomes = launch_jobs(good + [bad], "local", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)
    assert [o.run_id for o in outcomes] == [s.run_id for s in good + [bad]]
    assert [o.state for o in outcomes] == ["done", "done", "failed"]
    assert "simulated env fault" in outcomes[2].reason
    store = RunStore(results_dir)
    assert all(store.folder(s).state() == DONE for s in good)
    assert store.folder(bad).status()["state"] == "failed"
    # worker processes ran the jobs, not this one (one worker may have run them all)
    pids = {store.folder(s).status()["pid"] for s in good + [bad]}
    assert 1 <= len(pids) <= 2 and os.getpid() not in pids
    again = launch_jobs(good + [bad], "local", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)
    assert [o.state for o in again] == ["skipped", "skipped", "failed"]


INTERRUPTIBLE = """
import json, sys
import tests.toy_task
from harness.launch import LaunchInterrupted, launch_jobs
from harness.protocol.spec import RunSpec

specs = [RunSpec("bc", "toy_reach", s, "quick", (("batch_size", 16), ("hidden", 16), ("updates_per_env_step", 0.05))) for s in (0, 1, 2)]
try:
    launch_jobs(specs, "local", 2, sys.argv[1], sys.argv[2], "cpu", imports=["tests.toy_task"], show_progress=False)
except LaunchInterrupted as stop:
    print(json.dumps([o.to_dict() for o in stop.outcomes]))
    sys.exit(130)
"""


def test_ctrl_c_stops_workers_and_leaves_runs_resumable(results_dir, data_dir):
    env = dict(os.environ, HARNESS_CHECKPOINT_EVERY_S="1", PYTHONPATH=str(REPO))
    proc = subprocess.Popen([sys.executable, "-c", INTERRUPTIBLE, str(results_dir), str(data_dir)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    store = RunStore(results_dir)
    specs = [RunSpec("bc", "toy_reach", s, "quick", (("batch_size", 16), ("hidden", 16), ("updates_per_env_step", 0.05))) for s in (0, 1, 2)]
    deadline = time.monotonic() + 90
    while not all(store.folder(s).last_checkpoint.exists() for s in specs[:2]):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "runs did not checkpoint in time"
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)  # what Ctrl-C does to the launcher
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    outcomes = {o["run_id"]: o for o in json.loads(out.strip().splitlines()[-1])}
    for spec in specs[:2]:
        folder = store.folder(spec)
        assert folder.state() == PARTIAL  # not done, not locked: resumable
        assert folder.load_checkpoint() is not None
        assert "JobInterrupted" in folder.status()["reason"]
        assert outcomes[spec.run_id]["state"] == "interrupted"
        assert "resumes from its last checkpoint" in outcomes[spec.run_id]["reason"]
    assert outcomes[specs[2].run_id]["state"] in ("not started", "interrupted")


COMPILED_STEP = """
import json, sys
import tests.toy_task
from harness.launch import LaunchInterrupted, launch_jobs
from harness.protocol.spec import RunSpec

specs = [RunSpec("bc", "toy_reach_compiled", s, "smoke") for s in range(int(sys.argv[3]))]
try:
    outcomes = launch_jobs(specs, "local", 2, sys.argv[1], sys.argv[2], "cpu", imports=["tests.toy_task"], show_progress=False)
except LaunchInterrupted as stop:
    print(json.dumps([o.to_dict() for o in stop.outcomes]))
    sys.exit(130)
print(json.dumps([o.to_dict() for o in outcomes]))
"""


@pytest.mark.parametrize(("jobs", "stop"), [(1, signal.SIGTERM), (2, signal.SIGINT)], ids=["one-job-sigterm", "pool-ctrl-c"])
def test_a_stop_that_compiled_code_wraps_is_an_interruption_not_a_failure(results_dir, data_dir, tmp_path, jobs, stop):
    """numba turns a KeyboardInterrupt raised inside its code into a SystemError; the launch must
    still stop with 130 and leave resumable runs, not count a failure and go on."""
    marks = tmp_path / "in_step"
    marks.mkdir()
    env = dict(os.environ, TOY_IN_STEP_DIR=str(marks), PYTHONPATH=str(REPO))
    proc = subprocess.Popen([sys.executable, "-c", COMPILED_STEP, str(results_dir), str(data_dir), str(jobs)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    store = RunStore(results_dir)
    specs = [RunSpec("bc", "toy_reach_compiled", s, "smoke") for s in range(jobs)]
    deadline = time.monotonic() + 90
    while len(list(marks.iterdir())) < jobs:  # every job is inside a training step
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "runs did not reach a training step in time"
        time.sleep(0.05)
    time.sleep(0.1)
    proc.send_signal(stop)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    outcomes = json.loads(out.strip().splitlines()[-1])
    assert [o["state"] for o in outcomes] == ["interrupted"] * jobs
    for spec in specs:
        folder = store.folder(spec)
        assert folder.state() == PARTIAL
        assert "Interrupt" in folder.status()["reason"] and "SystemError" not in folder.status()["reason"]
