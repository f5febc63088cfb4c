"""`harness status`: the state, progress, last success and failure reason of every run under a
results folder, grouped by budget/method/task (or flat with --all, or JSON), in 80 columns."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from harness.cli import main
from harness.protocol.spec import RunSpec
from harness.records.status import collect
from harness.records.store import RunFolder
from harness.runner import run_one


def _copy_as(results, source: RunFolder, seed: int) -> RunFolder:
    target = RunFolder(source.path.with_name(f"seed{seed}"))
    shutil.copytree(source.path, target.path)
    spec = json.loads(target.spec_file.read_text())
    target.spec_file.write_text(json.dumps(spec | {"seed": seed, "run_id": spec["run_id"].replace("seed0", f"seed{seed}")}))
    target.summary_file.unlink()
    return target


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """bc and dt done; dt seed 1 killed (status still says running, no lock), seed 2 failed,
    seed 3 running (its lock held here) half-way through the online budget."""
    root = tmp_path_factory.mktemp("status")
    results, data = root / "results", root / "data"
    for method in ("bc", "dt"):
        run_one(RunSpec(method, "toy_reach", 0, "smoke"), results, data, device="cpu", show_progress=False)
    done = RunFolder(results / "smoke" / "toy_reach" / "dt" / "default" / "seed0")
    killed = _copy_as(results, done, 1)
    killed.write_status(state="running")
    _copy_as(results, done, 2).mark_failed("RuntimeError: boom")
    running = _copy_as(results, done, 3)
    running.write_status(state="running")
    lines = running.csv("eval").read_text().splitlines()
    running.csv("eval").write_text("\n".join(lines[:-1]) + "\n")  # the final evaluation not yet made
    with running.csv("train").open(newline="") as handle:
        train = list(csv.DictReader(handle))
    with running.csv("train").open("w", newline="") as handle:  # nor the training past step 40
        writer = csv.DictWriter(handle, fieldnames=list(train[0]))
        writer.writeheader()
        writer.writerows(r for r in train if int(r["env_steps"]) <= 40)
    with running.lock():
        yield results


def test_each_run_reads_as_its_state_with_progress_and_reason(grid):
    runs = {r.run_id.split("/")[2] + str(r.seed): r for r in collect(grid)}
    assert {k: r.state for k, r in runs.items()} == {"bc0": "done", "dt0": "done", "dt1": "partial", "dt2": "failed", "dt3": "running"}
    assert runs["dt0"].env_steps == runs["dt0"].budget_steps == 80 and runs["dt0"].success_once is not None
    assert runs["dt2"].reason == "RuntimeError: boom" and runs["dt0"].reason == ""
    assert runs["dt3"].env_steps == 40 and runs["dt3"].eta_s is not None and runs["dt3"].eta_s >= 0
    assert runs["dt0"].eta_s is None


def test_grouped_table_fits_80_columns_with_a_total_line(grid, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    main(["status", "--results", str(grid)])
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= 80
    assert "smoke/dt/toy_reach" in out and "smoke/bc/toy_reach" in out
    assert out.strip().splitlines()[-1] == "5 run(s): 2 done / 1 running / 1 failed / 1 partial"
    main(["status", "--results", str(grid), "--all", "--method", "dt"])
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= 80
    assert "boom" in out and "smoke/toy_reach/bc" not in out
    assert out.strip().splitlines()[-1] == "4 run(s): 1 done / 1 running / 1 failed / 1 partial"


def test_json_lists_every_run_and_the_totals(grid, capsys):
    main(["status", "--results", str(grid), "--json"])
    report = json.loads(capsys.readouterr().out)
    assert report["totals"] == {"done": 2, "running": 1, "failed": 1, "partial": 1, "runs": 5}
    assert {r["state"] for r in report["runs"]} == {"done", "running", "failed", "partial"}


@pytest.mark.parametrize("args", [["--budget", "smok"], ["--results", "/nonexistent/results"], ["--task", "nope"]])
def test_bad_filters_are_one_line_errors(grid, capsys, args):
    with pytest.raises(SystemExit) as exc:
        main(["status", "--results", str(grid), *args])
    assert exc.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
