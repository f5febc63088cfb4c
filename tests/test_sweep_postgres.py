"""Sweep workers on several processes against a REAL PostgreSQL server (RDB storage, as for
workers on several machines): the study ends with exactly the requested trials, and a worker
killed with SIGKILL mid-trial leaves it resumable. Skipped only when no server can be started
here (no binaries, no `postgres` user, ...); in CI (CI=true) that is a failure instead."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from harness.sweep.cli import build_config, run_sweep
from harness.sweep.study import open_storage, prepare_study
from tests.crash_helpers import signal_a_worker_mid_trial
from tests.postgres_server import PostgresServer, PostgresUnavailable

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


@pytest.fixture(scope="module")
def postgres_url():
    try:
        pytest.importorskip("psycopg2") if os.environ.get("CI") != "true" else __import__("psycopg2")
        server = PostgresServer()
        url = server.start()
    except (PostgresUnavailable, OSError, subprocess.SubprocessError, ImportError) as exc:
        message = f"no PostgreSQL server could be started: {exc}"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    yield url
    server.stop()


def make_config(tmp_path, data_dir, url, study, trials):
    config = build_config(None, None, "bc_smoke_test", trials, 2, None, url, study, None, tmp_path / "results", data_dir, "cpu", [], "test", imports=["tests.toy_task"], heartbeat_s=2)
    config.env = {"HARNESS_QUIET": "1", "HARNESS_TORCH_THREADS": "1"}
    return config


def start_workers(config, n):
    path = config.write()
    env = dict(os.environ, PYTHONPATH=str(REPO), HARNESS_IMPORTS="tests.toy_task")  # the modules its config may name
    return [
        subprocess.Popen([sys.executable, "-m", "harness.sweep.study", str(path), "--worker-index", str(i)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for i in range(n)
    ]


def counts(study):
    trials = study.get_trials(deepcopy=False)
    return {s: sum(1 for t in trials if t.state == s) for s in TrialState}


def test_two_workers_end_with_exactly_the_requested_trials(tmp_path, data_dir, postgres_url):
    config = make_config(tmp_path, data_dir, postgres_url, "pg-exact", 5)
    study, report = prepare_study(config)
    assert report.enqueued == 5
    procs = start_workers(config, 2)
    for p in procs:
        assert p.wait(180) == 0, p.communicate()
    c = counts(study)
    assert c[TrialState.COMPLETE] + c[TrialState.PRUNED] == 5
    assert len(study.get_trials(deepcopy=False)) == 5  # nothing lost, nothing extra
    by_worker = [t.user_attrs["worker"]["index"] for t in study.get_trials(deepcopy=False)]
    assert set(by_worker) <= {0, 1}  # the workers' trials (one may have taken them all: only the total is fixed)
    assert len({t.number for t in study.trials}) == 5
    # a second launch of the same command adds nothing
    _, again = prepare_study(config)
    assert again.enqueued == 0


def test_a_worker_killed_mid_trial_leaves_the_study_resumable(tmp_path, data_dir, postgres_url):
    config = make_config(tmp_path, data_dir, postgres_url, "pg-kill", 4)
    study, _ = prepare_study(config)
    procs = start_workers(config, 2)
    victim = signal_a_worker_mid_trial(study, procs, signal.SIGKILL, config.results)  # whichever is first seen mid-trial
    survivor = next(p for p in procs if p is not victim)
    victim.wait(30)
    assert survivor.wait(180) == 0, survivor.communicate()
    c = counts(study)
    assert c[TrialState.RUNNING] == 1  # the killed worker's trial: nobody can tell it failed yet
    assert c[TrialState.COMPLETE] + c[TrialState.PRUNED] == 3 and c[TrialState.WAITING] == 0
    # rerunning the same command: the dead worker's trial is failed, its slot replaced, and the
    # study completes to exactly the cap
    result = run_sweep(config, "local", 1, show_progress=False)
    assert result.prepared.stale_failed == 1 and result.prepared.enqueued == 1
    study = optuna.load_study(study_name="pg-kill", storage=open_storage(postgres_url))
    c = counts(study)
    assert c[TrialState.COMPLETE] + c[TrialState.PRUNED] == 4
    assert c[TrialState.FAIL] == 1 and c[TrialState.RUNNING] == 0 and c[TrialState.WAITING] == 0
    failed = [t for t in study.trials if t.state == TrialState.FAIL][0]
    assert failed.user_attrs["worker"]["pid"] == victim.pid
