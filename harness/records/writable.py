"""Pre-flight: can this process write where a command will write? Checked by writing (and
removing) a probe file, since permission bits do not tell (root, `chattr +i`, read-only mounts)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from harness.errors import UserError


def check_writable(path: Path, option: str) -> None:
    """UserError (one line) unless files can be created in `path` (or, if it does not exist
    yet, in its nearest existing parent, where it would be made). Writes nothing that stays."""
    target = Path(path)
    existing = target
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise UserError(f"{option} {path}: {existing} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing, prefix=".harness-write-probe."):
            pass
    except OSError as exc:
        raise UserError(f"{option} {path}: cannot write in {existing} ({exc.strerror}): give a writable folder, or make it writable") from None
