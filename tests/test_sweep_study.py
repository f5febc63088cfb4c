"""Sweeps on a JournalStorage file: two worker processes share a study and end with exactly
the requested number of trials; an interrupted worker puts its slot back; a study whose
worker died resumes to the cap; the one-at-a-time grid; pruning reports; the outputs."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import typer
from optuna.trial import TrialState
from typer.testing import CliRunner

from harness.errors import UserError
from harness.sweep.cli import build_config, run_sweep, sweep_command
from harness.sweep.objective import TrialObjective, TrialSettings
from harness.sweep.study import claim_trial, open_storage, prepare_study, redact
from tests.crash_helpers import signal_a_worker_mid_trial


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


REPO = Path(__file__).resolve().parents[1]


def config_for(tmp_path, data_dir, trials=4, seeds=2, mode=None, study=None, overrides=()):
    return build_config(
        None,
        None,
        "bc_smoke_test",
        trials,
        seeds,
        None,
        None,
        study,
        mode,
        tmp_path / "results",
        data_dir,
        "cpu",
        list(overrides),
        "harness sweep --storage postgresql://u:secret@h/db",
        imports=["tests.toy_task"],
    )


def states(study):
    trials = study.get_trials(deepcopy=False)
    return {s: sum(1 for t in trials if t.state == s) for s in TrialState}


def wait_for(predicate, timeout=120, procs=()):
    deadline = time.monotonic() + timeout
    while not predicate():
        for p in procs:
            assert p.poll() is None or p.returncode == 0, p.communicate()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.2)


def start_workers(config_path, n):
    env = dict(os.environ, PYTHONPATH=str(REPO), HARNESS_IMPORTS="tests.toy_task")  # the modules its config may name
    return [
        subprocess.Popen([sys.executable, "-m", "harness.sweep.study", str(config_path), "--worker-index", str(i)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for i in range(n)
    ]


def test_two_workers_fill_exactly_the_cap_and_an_interrupted_worker_puts_its_slot_back(tmp_path, data_dir):
    config = config_for(tmp_path, data_dir, trials=4, seeds=2)
    study, report = prepare_study(config)
    assert report.enqueued == 4 and states(study)[TrialState.WAITING] == 4
    config.env = {"HARNESS_QUIET": "1", "HARNESS_TORCH_THREADS": "1"}
    procs = start_workers(config.write(), 2)
    # a stopped worker (whichever is first seen mid-trial): its trial's slot goes back to the queue
    victim = signal_a_worker_mid_trial(study, procs, signal.SIGTERM, config.results)
    assert victim.wait(60) == 130, victim.communicate()
    for other in procs:
        assert other is victim or other.wait(180) == 0, other.communicate()
    interrupted = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.FAIL]
    assert len(interrupted) == 1 and "interrupted" in interrupted[0].user_attrs
    assert states(study)[TrialState.RUNNING] == 0
    # whatever the second worker did not finish is finished by a rerun; the cap holds exactly
    result = run_sweep(config, "local", 2, show_progress=False)
    counts = states(study)
    assert counts[TrialState.COMPLETE] + counts[TrialState.PRUNED] == 4
    assert counts[TrialState.WAITING] == counts[TrialState.RUNNING] == 0 and counts[TrialState.FAIL] == 1
    assert result.complete and result.finished == 4
    finished = [t for t in study.get_trials(deepcopy=False) if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert len({t.number for t in finished}) == 4
    assert {t.user_attrs["worker"]["index"] for t in finished} <= {0, 1}
    assert study.user_attrs["command"] == "harness sweep --storage postgresql://u:***@h/db"
    for name in ("trials.csv", "runs.csv", "importances.json", "sensitivity.csv", "claims.json", "study.json", "slice_lr.png", "slice_hidden.png"):
        assert (result.out_dir / name).exists(), name
    runs = (result.out_dir / "runs.csv").read_text()
    assert all(rid in runs for t in finished for rid in t.user_attrs["run_ids"])


def test_a_study_whose_worker_died_resumes_to_the_cap(tmp_path, data_dir):
    config = config_for(tmp_path, data_dir, trials=3, seeds=1)
    study, _ = prepare_study(config)
    storage = open_storage(config.storage)
    trial = claim_trial(study, storage)  # a worker took this slot, then was SIGKILLed
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True, check=True)
    trial.set_user_attr("worker", {"host": socket.gethostname(), "pid": int(dead.stdout), "start": "0"})
    result = run_sweep(config, "local", 1, show_progress=False)
    assert result.prepared.stale_failed == 1 and result.prepared.enqueued == 1
    assert result.counts["COMPLETE"] + result.counts["PRUNED"] == 3 and result.counts["FAIL"] == 1
    failed = study.trials[trial.number]
    assert failed.state == TrialState.FAIL and "worker process died" in failed.user_attrs["fail_reason"]
    again = run_sweep(config, "local", 1, show_progress=False)  # nothing left to do
    assert again.prepared.enqueued == 0 and again.counts == result.counts
    with pytest.raises(UserError, match="made with different seeds"):
        prepare_study(config_for(tmp_path, data_dir, trials=3, seeds=2, study=config.study))


def test_one_at_a_time_grid_runs_each_point_once_and_reports_sensitivity(tmp_path, data_dir):
    config = config_for(tmp_path, data_dir, seeds=1, mode="grid", trials=None)
    assert config.cap == 6 and config.study.endswith("-grid")
    result = run_sweep(config, "local", 1, show_progress=False)
    study = optuna.load_study(study_name=config.study, storage=open_storage(config.storage))
    trials = study.get_trials(deepcopy=False)
    assert [t.state for t in trials] == [TrialState.COMPLETE] * 6
    varied = [t.user_attrs["varied"] for t in trials]
    assert varied == ["baseline", "lr", "lr", "explore_std", "explore_std", "hidden"]
    baseline = trials[0]
    assert baseline.user_attrs["overrides"] == {} and "/default/seed0" in baseline.user_attrs["run_ids"][0]
    assert trials[5].user_attrs["overrides"] == {"hidden": 16}
    rows = (result.out_dir / "sensitivity.csv").read_text().splitlines()
    assert sum(r.startswith("hidden,") for r in rows) == 2 and sum(r.startswith("lr,") for r in rows) == 3
    claims = json.loads((result.out_dir / "claims.json").read_text())
    assert claims["explore_std"]["values_inside"] == [0.0, 0.1, 0.3] and claims["explore_std"]["holds"] is not None
    again = run_sweep(config, "local", 1, show_progress=False)
    assert again.prepared.enqueued == 0 and again.finished == 6


class AlwaysPrune(optuna.pruners.BasePruner):
    def prune(self, study, trial):
        return True


def test_each_seed_reports_its_eval_curve_and_a_bad_trial_is_pruned_between_seeds(tmp_path, data_dir):
    from harness.sweep.space import load_space

    space = load_space(REPO / "sweeps" / "bc_smoke_test.yaml", "bc", "toy_reach", "smoke")
    settings = TrialSettings("bc", "toy_reach", "smoke", [0, 1], {n: p.distribution() for n, p in space.params.items()}, {}, str(tmp_path / "results"), str(data_dir), "cpu")
    study = optuna.create_study(direction="maximize")
    trial = study.ask()
    assert 0.0 <= TrialObjective(settings)(trial) <= 1.0
    frozen = study.trials[0]
    assert sorted(frozen.intermediate_values) == [0, 1, 2, 3, 4, 5]  # 3 evals x 2 seeds
    assert len(frozen.user_attrs["run_ids"]) == 2 and len(frozen.user_attrs["final_success_once"]) == 2
    pruning = optuna.create_study(direction="maximize", pruner=AlwaysPrune())
    trial = pruning.ask()
    with pytest.raises(optuna.TrialPruned, match="after 1 of 2 seeds"):
        TrialObjective(settings)(trial)
    assert len(pruning.trials[0].user_attrs["final_success_once"]) == 1


def test_sweep_command_through_typer(tmp_path, data_dir):
    app = typer.Typer()
    app.command("sweep")(sweep_command)
    app.command("noop")(lambda: None)
    base = ["sweep", "--space", "bc_smoke_test", "--trials", "2", "--seeds-per-trial", "1", "--results", str(tmp_path / "r"), "--data-dir", str(data_dir), "--device", "cpu", "--workers", "1"]
    dry = CliRunner().invoke(app, base + ["--dry-run"])
    assert dry.exit_code == 0, dry.output
    assert "bc_smoke_test-toy_reach-smoke-tpe" in dry.output and "explore_std" in dry.output
    assert not (tmp_path / "r").exists()
    ran = CliRunner().invoke(app, base)
    assert ran.exit_code == 0, ran.output
    assert "2/2 finished" in ran.output and "outputs in" in ran.output
    again = CliRunner().invoke(app, base + ["--report-only"])
    assert again.exit_code == 0 and "2/2 finished" in again.output
    bad = CliRunner().invoke(app, base + ["--mode", "bayes"])
    assert isinstance(bad.exception, UserError) and "unknown mode 'bayes'" in str(bad.exception)


def test_redact_hides_passwords():
    assert redact("postgresql://me:s3cr3t@db:5432/optuna") == "postgresql://me:***@db:5432/optuna"
    assert redact("postgresql://me@db/optuna") == "postgresql://me@db/optuna"


@pytest.mark.parametrize(
    "url, shown",
    [
        ("postgresql://me:p@ss@db:5432/optuna", "postgresql://me:***@db:5432/optuna"),  # '@' in the password: none of it shows
        ("postgresql://me:a@b@c@db/optuna", "postgresql://me:***@db/optuna"),
        ("postgresql://db/optuna?user=me&password=hunter2", "postgresql://db/optuna?user=me&password=***"),
        ("postgresql://db/optuna?Password=hunter2&sslmode=require", "postgresql://db/optuna?Password=***&sslmode=require"),
        ("cannot open postgresql://me:x@y@db/o?pwd=z (OperationalError)", "cannot open postgresql://me:***@db/o?pwd=*** (OperationalError)"),
    ],
)
def test_redact_hides_query_string_passwords_and_passwords_holding_at_signs(url, shown):
    assert redact(url) == shown
    assert not any(secret in redact(url) for secret in ("ss@", "hunter2", "b@c", "x@y", "=z"))
