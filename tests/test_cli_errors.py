"""Every failure a user can cause: one line naming the value and the valid choices, exit 2,
nothing written."""

import pytest

from tests.cli_helpers import harness


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["run", "--method", "nope", "--task", "lift"], "unknown method 'nope' (valid: "),
        (["run", "--method", "bc", "--task", "nope"], "unknown task 'nope' (valid: "),
        (["run", "--method", "bc", "--task", "lift", "--seeds", "3-1"], "bad seed range '3-1'"),
        (["run", "--method", "bc", "--task", "lift", "--set", "wat=1"], "--set wat: unknown key for method 'bc' (valid: "),
        (["run", "--method", "bc", "--task", "lift", "--set", "hidden=big"], "--set hidden='big': expected int"),
        (["run", "--method", "bc", "--task", "lift", "--budget", "huge"], "unknown budget 'huge' (valid: medium, paper, quick, smoke)"),
        (["run", "--method", "bc", "--task", "lift", "--device", "tpu"], "unknown device 'tpu' (valid: auto, cpu, cuda)"),
        (["run", "--method", "bc", "--task", "lift", "--dataset", "/nonexistent.hdf5"], "--dataset /nonexistent.hdf5: no such file"),
        (["run", "--method", "bc", "--task", "lift", "--obs-mode", "rgbd"], "task 'lift' has no observation mode 'rgbd' (valid: state)"),
        (["data", "--task", "lift", "--obs-mode", "pixels"], "task 'lift' has no observation mode 'pixels' (valid: state)"),
        (["bench", "nope"], "unknown benchmark 'nope' (valid: "),
        (["data", "--task", "nope"], "unknown task 'nope' (valid: "),
    ],
)
def test_user_error_is_one_line_exit_2_and_writes_nothing(tmp_path, args, needle):
    results = tmp_path / "results"
    proc = harness(*args, "--results", str(results)) if args[0] == "run" else harness(*args)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and needle in lines[0], lines[0]
    assert not results.exists()


def test_corrupt_dataset_file_is_a_user_error(tmp_path):
    bad = tmp_path / "bad.hdf5"
    bad.write_bytes(b"not an hdf5 file")
    proc = harness("run", "--method", "bc", "--task", "lift", "--budget", "smoke", "--dataset", str(bad), "--results", str(tmp_path / "r"))
    assert proc.returncode == 2, proc.stderr
    assert "unreadable" in proc.stderr and str(bad) in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_list_shows_methods_tasks_budgets():
    proc = harness("list")
    assert proc.returncode == 0, proc.stderr
    for word in ("methods", "tasks", "budget profiles", "bc", "lift", "nut_assembly", "smoke", "quick", "paper", "--obs-mode rgbd", "pick_cube -> pick_cube_rgbd"):
        assert word in proc.stdout
