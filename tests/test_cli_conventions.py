"""CLI conventions through the `harness` entry point (issue 13, items 1, 2, 3 and 5): one-line
usage errors with exit 2 and "did you mean", -h and --version, help without value placeholders
on flags, output that fits 80 columns and a log file, pytest's summary line, and read-only
folders caught before anything is written."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest
from rich.cells import cell_len

from tests.cli_helpers import ROOT, harness, harness_in_process

TOY = {"HARNESS_IMPORTS": "tests.toy_task", "COLUMNS": "80"}


def _one_error_line(proc: subprocess.CompletedProcess) -> str:
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, (proc.returncode, proc.stderr)
    assert lines[0].startswith("error: ") and "Traceback" not in proc.stderr
    return lines[0]


def test_usage_errors_are_one_line_exit_2_with_did_you_mean_and_help_and_version_work(tmp_path, capsys):
    """Item 1. One usage error, --version and the help go through a real `harness` process; the
    other usage errors through the same `main` in process."""
    results = tmp_path / "results"
    assert "unknown command 'rnu': did you mean 'run'?" in _one_error_line(harness("rnu"))
    cases = [
        (["run", "--methods", "e2dt", "--tsk", "lift"], "unknown options --methods (did you mean --method?), --tsk (did you mean --task?) for harness run"),
        (["run", "--seed", "abc"], "Invalid value for '--seed'"),
        (["run", "--method", "e2dx", "--task", "nut"], "unknown method 'e2dx' (valid: "),
        (["run", "--method", "e2dt", "--set", "k=0.1"], "--set k: unknown key for method 'e2dt'"),
    ]
    for args, needle in cases:
        line = _one_error_line(harness_in_process(capsys, *args, "--results", str(results)))
        assert needle in line, line
    both = _one_error_line(harness_in_process(capsys, "run", "--method", "e2dx", "--task", "nut", "--results", str(results)))
    assert "did you mean 'e2dt'?" in both and "unknown task 'nut'" in both and "did you mean 'nut_assembly'?" in both, both
    assert "did you mean 'k_over_n'" in _one_error_line(harness_in_process(capsys, "run", "--method", "e2dt", "--set", "k=0.1", "--results", str(results)))
    assert not results.exists()

    version = harness("--version")
    assert version.returncode == 0 and re.fullmatch(r"harness \d+\.\d+\.\d+ \(git ([0-9a-f]{40}(\+dirty)?|unknown)\)\n", version.stdout), version.stdout
    for args in (["-h"], ["--help"]):
        shown = harness(*args, env={"COLUMNS": "100"})
        assert shown.returncode == 0 and "Usage: harness" in shown.stdout, shown.stderr
    bare = harness(env={"COLUMNS": "100"})  # no command: the help, and no empty "error:" line
    assert "Usage: harness" in bare.stdout + bare.stderr and "error:" not in bare.stderr, bare.stderr
    run_help = harness("run", "-h", env={"COLUMNS": "100"})
    assert run_help.returncode == 0 and "Usage: harness" in run_help.stdout, run_help.stderr
    assert "KEY=VALUE" in run_help.stdout and "<bool>" not in run_help.stdout and "<list[str]>" not in run_help.stdout
    assert re.search(r"--dry-run\s+list the jobs", run_help.stdout), run_help.stdout


def _wider_than(text: str, width: int) -> list[str]:
    """Table lines (progress lines and sentences may be long: they are never cut)."""
    return [line for line in text.splitlines() if cell_len(line) > width and any(c in line for c in "│┃┏┗└┡")]


def test_output_fits_80_columns_and_a_log_file_gets_complete_plain_lines(tmp_path):
    """Item 2: in a log file (stdout not a terminal) the bars are complete plain lines, the
    records line is the real path on its own line, run ids and task names are whole, and no
    table is wider than 80 columns."""
    results, data = tmp_path / "results", tmp_path / "data"
    ran = harness("run", "--method", "bc", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--results", str(results), "--data-dir", str(data), env=TOY | {"HARNESS_QUIET": "0"})
    assert ran.returncode == 0, ran.stderr
    folder = results / "smoke" / "toy_reach" / "bc" / "default" / "seed0"
    assert f"records in {folder}" in ran.stdout.splitlines()
    assert "<run id>" not in ran.stdout and "…" not in ran.stdout
    assert any(line.startswith("offline logs toy_reach: 160/160 (100%)") for line in ran.stdout.splitlines()), ran.stdout
    assert any(re.match(r"bc online: 80/80 \(100%\), env steps, evals \d/3, elapsed ", line) for line in ran.stdout.splitlines()), ran.stdout
    assert "smoke/toy_reach/bc/default/seed0" in ran.stdout.splitlines()  # whole, on its own line
    assert _wider_than(ran.stdout, 80) == []

    listed = harness("list", env={"COLUMNS": "80"})
    assert listed.returncode == 0 and "…" not in listed.stdout
    assert _wider_than(listed.stdout, 80) == []
    for name in ("peg_insertion_rgbd", "rotate_valve_rgbd", "PegInsertionSide", "e2dt-diversity-only", "dataset_episodes", "eval_episodes"):
        assert name in listed.stdout, name


def test_pytest_shows_its_summary_line_however_it_is_called(tmp_path):
    """Item 3: pyproject's addopts must not add -q (with the user's -q it hides the summary)."""
    probe = tmp_path / "test_probe.py"
    probe.write_text("def test_one():\n    assert True\n")
    for extra in ([], ["-q"], ["--durations=15", "-q"]):
        # -n 0 after the addopts: one process, not two xdist workers (the summary line is the same; 9 s, not 23)
        proc = subprocess.run([sys.executable, "-m", "pytest", "-c", str(ROOT / "pyproject.toml"), "--rootdir", str(tmp_path), "-p", "no:cacheprovider", "-n", "0", *extra, str(probe)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert re.search(r"^(=+ )?1 passed", proc.stdout, re.MULTILINE), (extra, proc.stdout)


@contextmanager
def _immutable(path: Path):
    """`chattr +i` (root ignores permission bits); skipped where the filesystem lacks it."""
    path.mkdir(parents=True, exist_ok=True)
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        yield path
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=True)


def test_a_read_only_results_or_data_folder_is_one_line_before_anything_runs(tmp_path):
    """Item 5: an immutable --results folder, or an immutable data folder whose logs must be
    made, is one line and exit 2 before any rollout, and nothing is written."""
    args = ("run", "--method", "bc", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu")
    with _immutable(tmp_path / "results") as results:
        line = _one_error_line(harness(*args, "--results", str(results), "--data-dir", str(tmp_path / "data"), env=TOY))
        assert f"--results {results}: cannot write in {results}" in line, line
        assert list(results.iterdir()) == [] and not (tmp_path / "data").exists()
    with _immutable(tmp_path / "data") as data:
        line = _one_error_line(harness(*args, "--results", str(tmp_path / "r2"), "--data-dir", str(data), env=TOY))
        assert f"cannot write in {data}" in line, line
        assert list(data.iterdir()) == [] and not (tmp_path / "r2").exists()
