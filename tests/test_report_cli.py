"""`harness report` through Typer: reproducible bytes, user errors, stale outputs, the
sensitivity section, and a report over the records of real `smoke` runs end to end."""

from __future__ import annotations

import csv
import hashlib
import json
import re
import shutil

import pytest
import typer
from typer.testing import CliRunner

from harness.errors import UserError
from harness.report.cli import report_command
from tests.test_report_helpers import selection_rows, write_run

REPS = "200"


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command("report")(report_command)

    @app.command("noop")
    def _noop() -> None:  # a second command, so `report` stays a subcommand
        pass

    return app


def _report(*args: str):
    result = CliRunner().invoke(_app(), ["report", "--reps", REPS, *args])
    return result


def _digest(folder) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli") / "results"
    for seed, (a, b) in enumerate([(0.8, 0.4), (0.6, 0.5), (0.9, 0.3)]):
        write_run(root, "e2dt", "nut_assembly", seed, (0.1, a / 2, a), selection=selection_rows([0.1, 0.2], [0.8, 0.7]), config={"k_over_n": 0.1, "eta": 0.7})
        write_run(root, "dt", "nut_assembly", seed, (0.0, b / 2, b), selection=selection_rows([0.4, 0.5], [0.4, 0.3]))
        write_run(root, "e2dt", "pick_cube", seed, (0.2, a, a))
        write_run(root, "dt", "pick_cube", seed, (0.1, b, b))
    # a sweep: e2dt on nut_assembly with k_over_n set (two values, two seeds each)
    for value, finals in ((0.05, (0.3, 0.4)), (0.2, (0.7, 0.6))):
        for seed, final in enumerate(finals):
            write_run(root, "e2dt", "nut_assembly", seed, (0.1, final / 2, final), overrides={"k_over_n": value}, config={"k_over_n": value, "eta": 0.7})
    return root


@pytest.fixture(scope="module")
def built(results, tmp_path_factory):
    """One full report (with --compare-paper) shared by the tests that only read it."""
    out = tmp_path_factory.mktemp("built") / "reports"
    result = _report("--results", str(results), "--out", str(out), "--compare-paper")
    assert result.exit_code == 0, result.output
    assert "index.md" in result.output
    return out


def test_report_is_byte_identical_when_run_again(results, built):
    before = _digest(built)
    assert {"index.md", "results.csv", "tables/table1_robosuite.md", "tables/table1_robosuite.tex", "figures/maniskill_success.png", "figures/maniskill_success.pdf"} <= set(before)
    out = built.parent / "again"
    shutil.copytree(built, out)
    for path in sorted(out.rglob("*"), reverse=True):  # delete every output, run again
        path.unlink() if path.is_file() else path.rmdir()
    again = _report("--results", str(results), "--out", str(out), "--compare-paper")
    assert again.exit_code == 0, again.output
    assert _digest(out) == before  # tables, results.csv, index.md, PNG and PDF alike


def test_two_report_processes_with_different_hash_seeds_write_identical_bytes(results, built, tmp_path):
    """ "Reports are pure functions of run records" across processes too: nothing may depend on
    Python's per-process string hashing (PYTHONHASHSEED), e.g. a bootstrap seed taken from hash()."""
    from tests.cli_helpers import harness

    outs = [tmp_path / f"reports{seed}" for seed in (1, 2)]
    no_verdicts = tmp_path / "verdicts.yaml"  # as in-process reports here (conftest): no committed learning verdicts
    no_verdicts.write_text("[]\n")
    for seed, out in zip((1, 2), outs, strict=True):
        proc = harness("report", "--reps", REPS, "--results", str(results), "--out", str(out), "--compare-paper", "--learning-verdicts", str(no_verdicts), env={"PYTHONHASHSEED": str(seed)}, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr + proc.stdout
    first = _digest(outs[0])
    assert len(first) > 10 and _digest(outs[1]) == first
    assert first == _digest(built)  # and the same as the in-process report


def test_index_lists_runs_commits_and_embeds_every_table_and_figure(built):
    index = (built / "index.md").read_text()
    assert "- **budget**: `quick`" in index
    assert "`0123456789abcdef` (16 runs)" in index
    assert "| `nut_assembly` |" in index and "**3/5** (seeds 0-2)" in index
    assert "Runs with `--set` overrides (4" in index
    for md in sorted((built / "tables").glob("*.md")):
        assert md.read_text().splitlines()[0] in index  # the table's heading: embedded
    for png in sorted((built / "figures").glob("*.png")):
        assert f"](figures/{png.name})" in index
    assert "[n=3/5]" in index


def test_sensitivity_section_from_sweep_runs(built):
    table = (built / "tables" / "sensitivity_nut_assembly.md").read_text()
    assert "| k_over_n = 0.05 | 35.0 [" in table
    assert "| k_over_n = 0.1 |" in table and "| 3 (the default) |" in table  # the default-variant runs at the config's value
    assert "| k_over_n = 0.2 | 65.0 [" in table
    assert (built / "figures" / "sensitivity_nut_assembly.png").exists()
    rows = [r for r in csv.DictReader((built / "results.csv").open()) if r["item"] == "sensitivity_nut_assembly"]
    assert [(r["versus"], float(r["x"]), r["n_seeds"]) for r in rows] == [("k_over_n", 0.05, "2"), ("k_over_n", 0.1, "3"), ("k_over_n", 0.2, "2")]
    assert "No Optuna study files" in (built / "index.md").read_text()


def test_parameter_importances_from_an_optuna_journal(results, tmp_path):
    optuna = pytest.importorskip("optuna")
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    sweeps = results.parent / "sweeps_copy"
    shutil.copytree(results, sweeps / "results")
    (sweeps / "results" / "sweeps").mkdir()
    storage = JournalStorage(JournalFileBackend(str(sweeps / "results" / "sweeps" / "e2dt_nut.log")))
    study = optuna.create_study(study_name="e2dt_nut", storage=storage, direction="maximize", sampler=optuna.samplers.RandomSampler(seed=0))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study.optimize(lambda t: t.suggest_float("eta", 0.3, 0.95) - 0.1 * t.suggest_float("k_over_n", 0.04, 0.3), n_trials=12)
    out = tmp_path / "reports"
    small = ("--results", str(sweeps / "results"), "--out", str(out), "--tasks", "nut_assembly", "--methods", "e2dt")
    result = _report(*small)
    assert result.exit_code == 0, result.output
    table = (out / "tables" / "param_importances.md").read_text()
    assert "| e2dt_nut.log | e2dt_nut | eta |" in table and "k_over_n" in table
    assert "Parameter importances" in (out / "index.md").read_text()
    first = (out / "tables" / "param_importances.md").read_bytes()
    assert _report(*small).exit_code == 0
    assert (out / "tables" / "param_importances.md").read_bytes() == first


def test_filters_and_stale_outputs(results, built, tmp_path):
    out = tmp_path / "reports"
    shutil.copytree(built, out)  # an earlier, unfiltered report
    assert (out / "figures" / "maniskill_success.png").exists()
    (out / "paper_values.yaml").write_text("values: []\n")  # an input beside the outputs stays
    result = _report("--results", str(results), "--out", str(out), "--tasks", "nut_assembly", "--methods", "e2dt,dt")
    assert result.exit_code == 0, result.output
    assert not (out / "figures" / "maniskill_success.png").exists()  # not part of this report: removed
    assert not (out / "tables" / "table2_real_robot.md").exists()
    assert (out / "paper_values.yaml").read_text() == "values: []\n"
    assert "tasks nut_assembly; methods e2dt, dt" in (out / "index.md").read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--methods", "nope"], "--methods nope: no finished quick runs of that method under .* \\(valid: dt, e2dt\\)"),
        (["--tasks", "door_open"], "--tasks door_open: .*valid: nut_assembly, pick_cube"),
        (["--budget", "paper"], "--budget 'paper': no finished runs of that budget .*valid: quick"),
        (["--threshold", "50"], "--threshold 50.0: give the success rate as a fraction"),
        (["--expected-seeds", "0"], "--expected-seeds 0: must be >= 1"),
        (["--compare-paper", "--paper-values", "no/such.yaml"], "paper values file no/such.yaml not found"),
    ],
)
def test_user_errors_name_the_bad_value_and_write_nothing(results, tmp_path, args, message):
    out = tmp_path / "reports"
    result = _report("--results", str(results), "--out", str(out), *args)
    assert isinstance(result.exception, UserError)
    assert re.search(message, str(result.exception)), str(result.exception)
    assert not out.exists()


def test_no_runs_and_several_budgets_are_user_errors(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    result = _report("--results", str(empty), "--out", str(tmp_path / "out"))
    assert isinstance(result.exception, UserError) and "no finished runs under" in str(result.exception)
    write_run(tmp_path / "mixed", "dt", "lift", 0, (0.1, 0.2, 0.3), budget="quick")
    write_run(tmp_path / "mixed", "dt", "lift", 0, (0.1, 0.2, 0.3), budget="smoke")
    result = _report("--results", str(tmp_path / "mixed"), "--out", str(tmp_path / "out"))
    assert isinstance(result.exception, UserError) and "pick one with --budget (valid: quick, smoke)" in str(result.exception)
    assert _report("--results", str(tmp_path / "mixed"), "--out", str(tmp_path / "out"), "--budget", "smoke").exit_code == 0


def test_report_over_real_smoke_runs_end_to_end(tmp_path):
    from harness.protocol.spec import RunSpec
    from harness.registry import task_names
    from harness.runner import run_one

    task = "lift" if "lift" in task_names() else "toy_reach"
    results, data = tmp_path / "results", tmp_path / "data"
    for seed in (0, 1):
        outcome = run_one(RunSpec("bc", task, seed, "smoke"), results, data, device="cpu", show_progress=False)
        assert outcome.state == "done"
    out = tmp_path / "reports"
    result = _report("--results", str(results), "--out", str(out), "--expected-seeds", "2")
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((out / "results.csv").open()))
    finals = [json.loads((results / "smoke" / task / "bc" / "default" / f"seed{s}" / "summary.json").read_text())["final_success_once"] for s in (0, 1)]
    commits = {json.loads((results / "smoke" / task / "bc" / "default" / f"seed{s}" / "status.json").read_text())["git_commit"] for s in (0, 1)}
    cell = next(r for r in rows if r["task"] == task and r["method"] == "bc" and r["metric"] == "success_pct" and r["item"] in ("other_tasks", "table1_robosuite"))
    assert float(cell["value"]) == pytest.approx(sum(finals) / 2 * 100) and cell["n_seeds"] == "2"
    curve = [r for r in rows if r["item"].startswith("sample_efficiency") and r["method"] == "bc"]
    assert [int(r["x"]) for r in curve] == [0, 40, 80]
    index = (out / "index.md").read_text()
    assert f"| `{task}` | 2 (seeds 0,1) |" in index
    commit_line = next(line for line in index.splitlines() if line.startswith("- **harness commit(s)**"))
    assert all(f"`{c}`" in commit_line for c in commits)  # (a commit may land between the two runs)


def test_every_folder_left_out_is_listed_with_why(tmp_path):
    """Item 11 (issue 13): a finished run whose spec.json is garbage, and an unfinished run,
    are named on the command's output with the reason, not silently left out."""
    root = tmp_path / "results"
    for seed in (0, 1):
        write_run(root, "dt", "lift", seed, (0.1, 0.2, 0.3))
    garbage = write_run(root, "dt", "lift", 2, (0.1, 0.2, 0.3))
    garbage.spec_file.write_bytes(b"\x89garbage\xff")
    partial = write_run(root, "dt", "lift", 3, (0.1, 0.2, 0.3), state="running")
    result = _report("--results", str(root), "--out", str(tmp_path / "out"))
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("skipped ")]
    assert lines == [
        f"skipped {garbage.path}: spec.json is damaged (not a JSON object): delete the folder and run it again",
        f"skipped {partial.path}: not finished (partial, status running)",
    ], result.output
