"""The results layout: one folder per run, atomic writes, status, checkpoints with a backup.

    <results>/<budget>/<task>/<method>/<variant>/seed<N>/
        spec.json       the RunSpec (a job is a pure function of this file)
        config.json     the fully resolved config (defaults <- task <- budget <- --set) and budget,
                        the device the run started on
        status.json     state (running / done / failed), reason, command, git commit, versions, times,
                        segments (the device of every process that ran it: harness/records/device_segments.py)
        eval.csv        one row per evaluation (protocol metrics, see harness/protocol/evaluation.py)
        train.csv       the method's training diagnostics
        selection.csv   sampler diagnostics (E²DT and its ablations)
        variants.csv    evaluations of a method's other deployable policies (SkillTree's distilled tree)
        summary.json    the final numbers, written last: its presence with state=done means done
        log.txt         the run's log
        checkpoints/last.pt, checkpoints/last.prev.pt
        run.lock        held while a process runs it
        tensorboard/harness/  the records as TensorBoard scalars (harness/records/tensorboard_log.py)
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from harness.errors import UserError
from harness.protocol.spec import RunSpec
from harness.records.atomic_files import remove_temporaries_in, temporary_sibling, write_json_atomic
from harness.records.checkpoint_file import DamagedCheckpoint, checkpoint_bytes, load_checkpoint_file

NEW, PARTIAL, DONE, RUNNING = "new", "partial", "done", "running"


class RunFolder:
    def __init__(self, path: Path) -> None:
        self.path = path

    # file locations
    @property
    def spec_file(self) -> Path:
        return self.path / "spec.json"

    @property
    def config_file(self) -> Path:
        return self.path / "config.json"

    @property
    def status_file(self) -> Path:
        return self.path / "status.json"

    @property
    def summary_file(self) -> Path:
        return self.path / "summary.json"

    @property
    def log_file(self) -> Path:
        return self.path / "log.txt"

    @property
    def checkpoint_dir(self) -> Path:
        return self.path / "checkpoints"

    def csv(self, name: str) -> Path:
        return self.path / f"{name}.csv"

    # state
    def read_json(self, path: Path) -> dict[str, Any] | None:
        """The JSON object in `path`; None when it is missing or damaged (not UTF-8, not JSON,
        not an object): callers treat a damaged record as absent and rebuild it where they can."""
        try:
            data = json.loads(path.read_text())
        except (FileNotFoundError, NotADirectoryError, UnicodeDecodeError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def damaged(self, path: Path) -> bool:
        """The file is there but `read_json` cannot use it."""
        return path.is_file() and self.read_json(path) is None

    def status(self) -> dict[str, Any]:
        return self.read_json(self.status_file) or {}

    def state(self, lock_held: bool = False) -> str:
        """new (nothing there), done (summary written), running (locked by a live process), partial.

        A damaged status.json reads as partial: the run resumes from its checkpoint (or starts
        over without one), which rebuilds every record. `lock_held`: this process holds the
        lock (inside `lock()`), so the state read is final."""
        if not self.spec_file.exists():
            return NEW
        if self.status().get("state") == "done" and self.summary_file.exists():
            return DONE
        if not lock_held and self.is_locked():
            return RUNNING
        return PARTIAL

    def write_status(self, **fields: Any) -> None:
        status = self.status()
        status.update(fields)
        write_json_atomic(self.status_file, status)

    def mark_failed(self, reason: str) -> None:
        """status.json says `failed`, why, and when (the run stays partial: it resumes)."""
        self.write_status(state="failed", reason=reason, failed_at=datetime.now(UTC).isoformat(timespec="seconds"))

    def reset(self) -> None:
        """Remove every record (a partial run with no checkpoint starts over)."""
        for child in self.path.iterdir():
            if child.name == "run.lock":
                continue
            shutil.rmtree(child) if child.is_dir() else child.unlink()

    # locking
    @contextmanager
    def lock(self) -> Iterator[None]:
        """Held while a process writes this folder. On taking it, the temporaries a killed
        writer left (`.<name>.*.tmp` here and in checkpoints/) are removed: only the holder writes."""
        self.path.mkdir(parents=True, exist_ok=True)
        handle = (self.path / "run.lock").open("a")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            raise UserError(f"run {self.path} is being run by another process (run.lock is held)") from None
        try:
            self.remove_stale_temporaries()
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()

    def remove_stale_temporaries(self) -> list[Path]:
        return remove_temporaries_in(self.path) + remove_temporaries_in(self.checkpoint_dir)

    def is_locked(self) -> bool:
        lock_path = self.path / "run.lock"
        if not lock_path.exists():
            return False
        with lock_path.open("a") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            fcntl.flock(handle, fcntl.LOCK_UN)
        return False

    # checkpoints
    @property
    def last_checkpoint(self) -> Path:
        return self.checkpoint_dir / "last.pt"

    @property
    def backup_checkpoint(self) -> Path:
        return self.checkpoint_dir / "last.prev.pt"

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        """Write to a temp file, move `last` to `last.prev`, move the temp file to `last`."""
        data = checkpoint_bytes(state)
        tmp = temporary_sibling(self.last_checkpoint)
        with tmp.open("wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        if self.last_checkpoint.exists():
            os.replace(self.last_checkpoint, self.backup_checkpoint)
        os.replace(tmp, self.last_checkpoint)

    def load_checkpoint(self) -> dict[str, Any] | None:
        """The newest readable checkpoint (falls back to the backup if `last` is damaged), loaded
        as data only (harness/records/checkpoint_file.py). A file that names code raises the
        one-line UserError instead: a tampered checkpoint is no crash artefact (writes are
        atomic), so neither the backup nor a fresh start silently replaces it."""
        for path in (self.last_checkpoint, self.backup_checkpoint):
            if not path.exists():
                continue
            try:
                return load_checkpoint_file(path)
            except DamagedCheckpoint:
                continue
        return None


class RunStore:
    def __init__(self, root: Path | str) -> None:
        self.root = Path(root)

    def folder(self, spec: RunSpec) -> RunFolder:
        return RunFolder(self.root / spec.run_id)

    def iter_folders(self) -> Iterator[RunFolder]:
        """Every run folder under the root (anything holding a spec.json), in sorted order."""
        if not self.root.exists():
            return
        for spec_file in sorted(self.root.rglob("spec.json")):
            yield RunFolder(spec_file.parent)

    def finished(self) -> Iterator[RunFolder]:
        for folder in self.iter_folders():
            if folder.state() == DONE:
                yield folder
