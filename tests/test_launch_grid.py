"""Grid expansion, job files and the `run` command's launcher options (through harness.cli.app)."""

import json

import pytest
from typer.testing import CliRunner

from harness.errors import UserError
from harness.jobs import expand_jobs, job_states
from harness.launch import LAUNCHERS, check_launcher, launch_jobs
from harness.launch.job_file import JobFile
from harness.launch.job_file import main as job_file_main
from harness.launch.slurm import SlurmOptions
from harness.protocol.spec import RunSpec
from harness.records.store import DONE, NEW


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


def invoke(*args):
    """The real `harness` Typer app, in process (its console is widened so rows are not folded)."""
    from harness import cli

    cli.console.width = 200
    return CliRunner().invoke(cli.app, list(args))


def test_grid_expansion_is_methods_x_tasks_x_seeds():
    specs = expand_jobs("bc", "toy_reach", "0-4", "smoke", ["lr=0.01"])
    assert [s.seed for s in specs] == [0, 1, 2, 3, 4]
    assert len({s.run_id for s in specs}) == 5
    assert all(s.overrides == (("lr", 0.01),) for s in specs)
    with pytest.raises(UserError, match="unknown method"):
        expand_jobs("bc,nope", "toy_reach", "0", "smoke", [])


def test_dry_run_lists_jobs_and_states_writes_nothing(results_dir, data_dir):
    result = invoke("run", "--method", "bc", "--task", "toy_reach", "--seeds", "0-2", "--budget", "smoke", "--results", str(results_dir), "--dry-run")
    assert result.exit_code == 0, result.output
    assert "3 job(s)" in result.output and result.output.count("new") == 3
    assert "smoke/toy_reach/bc/default/seed2" in result.output
    assert not results_dir.exists()


def test_single_job_runs_in_process_then_is_skipped(results_dir, data_dir):
    args = ["run", "--method", "bc", "--task", "toy_reach", "--seed", "0", "--budget", "smoke", "--results", str(results_dir), "--data-dir", str(data_dir), "--device", "cpu"]
    first = invoke(*args)
    assert first.exit_code == 0, first.output
    assert "1 done" in first.output
    second = invoke(*args)
    assert second.exit_code == 0 and "already done" in second.output and "1 skipped" in second.output
    dry = invoke(*args, "--dry-run")
    assert "done" in dry.output
    assert job_states([RunSpec("bc", "toy_reach", 0, "smoke")], results_dir)[0][1] == DONE


def test_a_failing_job_exits_1_with_its_reason(results_dir, data_dir):
    result = invoke("run", "--method", "bc", "--task", "toy_reach_faulty", "--seed", "0", "--budget", "smoke", "--results", str(results_dir), "--data-dir", str(data_dir), "--device", "cpu")
    assert result.exit_code == 1, result.output
    assert "failed" in result.output and "simulated env fault" in result.output


def test_bad_launcher_options_are_one_line_user_errors():
    with pytest.raises(UserError, match="unknown launcher 'kube' \\(valid: local, ray, slurm\\)"):
        check_launcher("kube", None)
    with pytest.raises(UserError, match="--workers 0"):
        check_launcher("local", 0)
    with pytest.raises(UserError, match="unknown key"):
        SlurmOptions.load(None, partiton="x")
    with pytest.raises(UserError, match="no launchers/slurm_nope.yaml.*available: .*slurm_default.yaml"):
        SlurmOptions.load("nope")
    assert SlurmOptions.load("default", partition="debug").partition == "debug"
    assert set(LAUNCHERS) == {"local", "slurm", "ray"}


def test_job_file_round_trip_and_module_entry(results_dir, data_dir, capsys):
    spec = RunSpec("bc", "toy_reach", 3, "smoke", (("lr", 0.002),))
    job = JobFile(spec, str(results_dir), str(data_dir), "cpu", "test", imports=["tests.toy_task"], env={"HARNESS_QUIET": "1"})
    path = job.write()
    assert path == results_dir / "_jobs" / f"{spec.run_id}.json"
    again = JobFile.read(path)
    assert again.spec == spec and again.imports == ["tests.toy_task"]
    assert job_states([spec], results_dir)[0][1] == NEW  # a job file is not a run record
    assert job_file_main([str(path)]) == 0
    outcome = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert outcome["state"] == "done" and outcome["run_id"] == spec.run_id
    assert job_file_main([str(path)]) == 0  # a retry is safe: skipped
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["state"] == "skipped"


def test_launch_jobs_skips_done_runs_without_launching(results_dir, data_dir):
    spec = RunSpec("bc", "toy_reach", 0, "smoke")
    assert launch_jobs([spec], "local", 1, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)[0].state == "done"
    # any launcher: nothing pending, nothing started (ray/slurm would fail to start here otherwise)
    outcomes = launch_jobs([spec], "ray", 1, results_dir, data_dir, "cpu", show_progress=False)
    assert [o.state for o in outcomes] == ["skipped"] and outcomes[0].reason == "already done"
