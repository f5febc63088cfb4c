"""`harness export`: copy the small records of finished runs (no checkpoints, no logs) into another
results tree, e.g. the committed reference benchmark (reports/reference/records/), so that
`harness report` can render them anywhere."""

from __future__ import annotations

import shutil
from pathlib import Path

from harness.errors import UserError
from harness.records.store import RunStore

RECORD_FILES = ("spec.json", "config.json", "status.json", "eval.csv", "train.csv", "selection.csv", "summary.json")


def export_records(source: Path, dest: Path, only: list[str] | None = None) -> list[str]:
    """Copy RECORD_FILES of every finished run under `source` (run ids starting with one of `only`,
    if given) to the same run id under `dest`. Returns the run ids copied; a run already in `dest`
    is replaced whole (its files are written to a temporary folder first, then moved in)."""
    if not source.is_dir():
        raise UserError(f"--results {source}: no such folder")
    copied = []
    for folder in RunStore(source).finished():
        run_id = folder.path.relative_to(source).as_posix()
        if only and not any(run_id.startswith(prefix) for prefix in only):
            continue
        target = dest / run_id
        staging = target.with_name(target.name + ".export.tmp")
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir(parents=True)
        for name in RECORD_FILES:
            if (folder.path / name).is_file():
                shutil.copy2(folder.path / name, staging / name)
        shutil.rmtree(target, ignore_errors=True)
        staging.rename(target)
        copied.append(run_id)
    return copied
