"""Every failure a user can cause: one line naming the value and the valid choices, exit 2,
nothing written. Each case runs in an empty working directory with explicit --results and
--data-dir (where the command takes them), and all three must stay empty: a check that runs
too late (after the offline logs were made, a job file written, ...) leaves something there."""

import pytest

from tests.cli_helpers import harness, harness_in_process

RUN_LIFT = ["run", "--method", "bc", "--task", "lift", "--budget", "smoke"]
E2DT_LIFT = ["run", "--method", "e2dt", "--task", "lift", "--budget", "smoke"]


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "--method", "nope", "--task", "lift"], "unknown method 'nope' (valid: "),
        (["run", "--method", "bc", "--task", "nope"], "unknown task 'nope' (valid: "),
        ([*RUN_LIFT, "--seeds", "3-1"], "bad seed range '3-1'"),
        ([*RUN_LIFT, "--set", "wat=1"], "--set wat: unknown key for method 'bc' (valid: "),
        ([*RUN_LIFT, "--set", "hidden=big"], "--set hidden='big': expected int"),
        ([*RUN_LIFT, "--budget", "huge"], "unknown budget 'huge' (valid: credibility, medium, medium_long, paper, quick, smoke)"),
        ([*RUN_LIFT, "--device", "tpu"], "unknown device 'tpu' (valid: auto, cpu, cuda)"),
        ([*RUN_LIFT, "--launcher", "kube"], "unknown launcher 'kube' (valid: local, ray, slurm)"),
        ([*RUN_LIFT, "--workers", "0"], "--workers 0: must be >= 1"),
        ([*RUN_LIFT, "--eval-workers", "0"], "--eval-workers 0: must be >= 1 (or auto)"),
        ([*RUN_LIFT, "--eval-workers", "many"], "--eval-workers 'many': expected a number >= 1 or auto"),
        ([*RUN_LIFT, "--dataset", "/nonexistent.hdf5"], "--dataset /nonexistent.hdf5: no such file"),
        ([*RUN_LIFT, "--obs-mode", "rgbd"], "task 'lift' has no observation mode 'rgbd' (valid: state)"),
        # bad *values* of --set: every method's check_config runs in pre-flight, for every job
        ([*E2DT_LIFT, "--set", "H=0"], "H=0 is invalid (valid: an integer >= 1)"),
        ([*E2DT_LIFT, "--set", "eta=2"], "eta=2.0 is invalid (valid: a fraction in [0, 1)"),
        ([*E2DT_LIFT, "--set", "eta=-0.1"], "eta=-0.1 is invalid (valid: a fraction in [0, 1)"),
        ([*E2DT_LIFT, "--set", "k_over_n=0"], "k_over_n=0.0 is invalid (valid: a fraction in (0, 1]"),
        ([*E2DT_LIFT, "--set", "k_over_n=2"], "k_over_n=2.0 is invalid (valid: a fraction in (0, 1]"),
        ([*E2DT_LIFT, "--set", "lr=-1"], "lr=-1.0 is invalid (valid: a finite number > 0)"),
        ([*E2DT_LIFT, "--set", "lr=.inf"], "--set lr=.inf: expected a finite number"),
        ([*E2DT_LIFT, "--set", "lr=.nan"], "--set lr=.nan: expected a finite number"),
        ([*E2DT_LIFT, "--set", "log_std_min=0", "--set", "log_std_max=-1"], "log_std_max=-1.0 is invalid (valid: a number >= log_std_min=0.0)"),
        ([*RUN_LIFT, "--set", "lr=-1"], "lr=-1.0 is invalid (valid: a finite number > 0)"),
        ([*RUN_LIFT, "--set", "hidden=0"], "hidden=0 is invalid (valid: an integer >= 1)"),
        (["run", "--method", "sac", "--task", "lift", "--budget", "smoke", "--set", "learning_rate=0"], "learning_rate must be a finite number > 0"),
        # valid for dt (no selection diagnostics), not for e2dt: the grid's dt jobs are not written either
        (["run", "--method", "dt,e2dt", "--task", "lift", "--seeds", "0-1", "--budget", "smoke", "--set", "log_selection_diagnostics=false", "--set", "k_over_n=0"], "k_over_n=0.0 is invalid"),
        (["data", "--task", "lift", "--obs-mode", "pixels"], "task 'lift' has no observation mode 'pixels' (valid: state)"),
        (["data", "--task", "nope"], "unknown task 'nope' (valid: "),
        (["data", "--task", "lift", "--episodes", "0"], "--episodes 0: must be >= 1"),
        (["bench", "nope"], "unknown benchmark 'nope' (valid: "),
    ],
)
def test_user_error_is_one_line_exit_2_and_writes_nothing(tmp_path, args, needle, capsys, monkeypatch):
    """Through the console script's `main` in process, in the empty working directory (a real
    `harness` process prints the same line: tests/test_cli_conventions.py runs one)."""
    cwd, results, data = tmp_path / "cwd", tmp_path / "results", tmp_path / "data"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    options = {"run": ["--results", str(results), "--data-dir", str(data)], "data": ["--data-dir", str(data)]}.get(args[0], [])
    proc = harness_in_process(capsys, *args, *options)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and needle in lines[0], lines[0]
    assert not results.exists() and not data.exists()
    assert list(cwd.iterdir()) == []


def test_scientific_notation_is_a_float(tmp_path):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    proc = harness(*E2DT_LIFT, "--set", "lr=3e-4", "--set", "eta=7E-1", "--results", str(tmp_path / "r"), "--dry-run", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    from harness.method_config import parse_overrides

    assert parse_overrides("e2dt", ["lr=3e-4", "eta=7E-1"]) == (("eta", 0.7), ("lr", 0.0003))
    assert list(cwd.iterdir()) == [] and not (tmp_path / "r").exists()


def test_corrupt_dataset_file_is_a_user_error(tmp_path):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    bad = tmp_path / "bad.hdf5"
    bad.write_bytes(b"not an hdf5 file")
    proc = harness(*RUN_LIFT, "--dataset", str(bad), "--results", str(tmp_path / "r"), "--data-dir", str(tmp_path / "d"), cwd=cwd)
    assert proc.returncode == 2, proc.stderr
    assert "unreadable" in proc.stderr and str(bad) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists() and not (tmp_path / "d").exists() and list(cwd.iterdir()) == []


def test_list_shows_methods_tasks_budgets():
    proc = harness("list")
    assert proc.returncode == 0, proc.stderr
    for word in ("methods", "tasks", "budget profiles", "bc", "lift", "nut_assembly", "smoke", "quick", "paper", "--obs-mode rgbd", "pick_cube -> pick_cube_rgbd"):
        assert word in proc.stdout
