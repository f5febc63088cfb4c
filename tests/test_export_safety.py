"""`harness export` never harms its source and copies no links (issue #30 items 10 and 12):
a destination equal to, inside or holding the source is refused (exit 2) with the source left
byte for byte; a symlinked record file or run folder is skipped."""

from __future__ import annotations

import os

import pytest

from harness.errors import UserError
from harness.records.export import export_records
from tests.cli_helpers import harness
from tests.test_report_helpers import write_run


def _snapshot(root):
    return {p.relative_to(root): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


@pytest.fixture
def source(tmp_path):
    results = tmp_path / "results"
    done = write_run(results, "dt", "lift", 0, (0.0, 0.5, 1.0))
    (done.path / "checkpoints").mkdir()
    (done.path / "checkpoints" / "last.pt").write_bytes(b"weights")
    (done.path / "log.txt").write_text("log")
    (done.path / "tensorboard").mkdir()
    (done.path / "tensorboard" / "events").write_bytes(b"tb")
    return results


def test_export_into_its_own_results_folder_is_refused_in_one_line_exit_2(source):
    before = _snapshot(source)
    result = harness("export", "--results", str(source), "--to", str(source))
    assert result.returncode == 2, result.stderr + result.stdout
    assert len(result.stderr.strip().splitlines()) == 1 and f"--to {source}" in result.stderr
    assert _snapshot(source) == before  # checkpoints, log.txt and tensorboard/ all still there


@pytest.mark.parametrize("where", ["inside", "inside-run", "holds", "via-link"])
def test_export_overlapping_the_source_is_refused_and_leaves_it_untouched(source, tmp_path, where):
    dest = {"inside": source / "exported", "inside-run": source / "quick", "holds": tmp_path, "via-link": tmp_path / "alias"}[where]
    if where == "via-link":
        dest.symlink_to(source)
    before = _snapshot(source)
    with pytest.raises(UserError, match="--results"):
        export_records(source, dest)
    assert _snapshot(source) == before


def test_export_skips_symlinked_record_files_and_run_folders(source, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("not a record")
    run = source / "quick" / "lift" / "dt" / "default" / "seed0"
    (run / "eval.csv").rename(tmp_path / "real_eval.csv")
    os.symlink(secret, run / "eval.csv")  # a linked eval.csv
    other = write_run(tmp_path / "elsewhere", "dt", "lift", 1, (0.0, 0.5, 1.0))
    os.symlink(other.path, source / "quick" / "lift" / "dt" / "default" / "seed1")  # a linked run folder
    copied = export_records(source, tmp_path / "ref")
    assert copied == ["quick/lift/dt/default/seed0"]
    exported = tmp_path / "ref" / copied[0]
    assert not (exported / "eval.csv").exists() and (exported / "summary.json").is_file()
    assert not any(p.is_symlink() for p in (tmp_path / "ref").rglob("*"))
    assert "not a record" not in "".join(p.read_text() for p in (tmp_path / "ref").rglob("*") if p.is_file())
