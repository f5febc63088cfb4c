"""The Slurm launcher, for real through submitit's `local` cluster backend (same job array,
pickling, result files and checkpoint/requeue path as on Slurm, without a Slurm cluster)."""

import os
import signal
import time

import pytest

from harness.launch import launch_jobs
from harness.launch.job_file import JobFile
from harness.launch.slurm import SlurmJob, SlurmOptions, make_executor
from harness.protocol.spec import RunSpec
from harness.records.store import DONE, RunStore


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


submitit = pytest.importorskip("submitit")


def test_job_array_runs_jobs_and_reports_a_failing_one(results_dir, data_dir):
    good = RunSpec("bc", "toy_reach", 0, "smoke")
    bad = RunSpec("bc", "toy_reach_faulty", 0, "smoke")  # the env raises in train()
    options = SlurmOptions.load("local_test")
    outcomes = launch_jobs([good, bad], "slurm", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], slurm=options, show_progress=False)
    assert [o.state for o in outcomes] == ["done", "failed"]
    assert "simulated env fault" in outcomes[1].reason
    assert all(o.launcher == "slurm" and o.extra["slurm_job_id"] for o in outcomes)
    assert RunStore(results_dir).folder(good).state() == DONE
    assert (results_dir / "_launch" / "slurm").is_dir()  # submitit's logs and pickles


def test_preempted_task_is_requeued_and_resumes_from_its_checkpoint(results_dir, data_dir, monkeypatch):
    monkeypatch.setenv("HARNESS_CHECKPOINT_EVERY_S", "1")
    spec = RunSpec("bc", "toy_reach", 0, "quick", (("batch_size", 16), ("hidden", 16), ("updates_per_env_step", 0.05)))
    job = JobFile(spec, str(results_dir), str(data_dir), "cpu", imports=["tests.toy_task"], env={"HARNESS_QUIET": "1", "HARNESS_TORCH_THREADS": "1"})
    path = job.write()
    executor = make_executor(SlurmOptions.load("local_test"), results_dir / "_launch" / "slurm" / "%j", None)
    sjob = executor.submit(SlurmJob(["tests.toy_task"]), str(path))  # the modules this launcher imports
    folder = RunStore(results_dir).folder(spec)
    deadline = time.monotonic() + 120
    while not folder.last_checkpoint.exists():
        assert not sjob.done(), sjob.stderr()
        assert time.monotonic() < deadline
        time.sleep(0.2)
    # what Slurm does before preempting a task: USR2 to the task -> submitit calls
    # SlurmJob.checkpoint() (resubmit the same job file) and requeues; the rerun resumes
    os.kill(folder.status()["pid"], signal.SIGUSR2)
    outcome = sjob.result()
    assert outcome["state"] == "done", outcome
    status = folder.status()
    assert status["state"] == "done" and len(status["resumed_at"]) == 1
    assert "requeued" in folder.log_file.read_text()
