"""`harness export`: copy the small records of finished runs (no checkpoints, no logs) into another
results tree, e.g. the committed reference benchmark (reports/reference/records/), so that
`harness report` can render them anywhere.

Records are copied as files, never as links: a record file, a run folder or any folder on the
way to it that is a symlink is skipped (a linked `eval.csv` could name any file on the machine),
and the destination may not overlap the source (equal, inside it, or holding it: replacing a
run at the same path would delete its checkpoints and logs)."""

from __future__ import annotations

import os
import shutil
import stat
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
    check_trees_apart(source, dest)
    copied = []
    for folder in RunStore(source).finished():
        run_id = folder.path.relative_to(source).as_posix()
        if only and not any(run_id.startswith(prefix) for prefix in only):
            continue
        if _through_a_link(source, folder.path):
            continue
        target = dest / run_id
        staging = target.with_name(target.name + ".export.tmp")
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir(parents=True)
        for name in RECORD_FILES:
            _copy_regular_file(folder.path / name, staging / name)
        shutil.rmtree(target, ignore_errors=True)
        staging.rename(target)
        copied.append(run_id)
    return copied


def check_trees_apart(source: Path, dest: Path) -> None:
    """UserError if `dest` is `source`, inside it, or holds it (after resolving links)."""
    src, dst = source.resolve(), dest.resolve()
    if dst == src or src in dst.parents or dst in src.parents:
        where = "is" if dst == src else "is inside" if src in dst.parents else "holds"
        raise UserError(f"--to {dest}: {where} --results {source}; export into a folder outside the results tree (e.g. reports/reference/records)")


def _copy_regular_file(path: Path, target: Path) -> bool:
    """Copy `path` if it is a regular file and no symlink (opened with O_NOFOLLOW: no race
    between a check and the copy); False otherwise (missing, a link, a fifo, ...)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return False
    with os.fdopen(fd, "rb") as handle:
        info = os.fstat(handle.fileno())
        if not stat.S_ISREG(info.st_mode):
            return False
        target.write_bytes(handle.read())
    os.utime(target, ns=(info.st_atime_ns, info.st_mtime_ns))
    return True


def _through_a_link(source: Path, folder: Path) -> bool:
    """The run folder, or a folder between it and `source`, is a symlink."""
    path = folder
    while path != source:
        if path.is_symlink():
            return True
        path = path.parent
    return False
