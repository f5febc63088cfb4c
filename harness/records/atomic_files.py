"""Write-then-rename file writes, so a reader never sees a half-written file.

Temporary files are named `.<target name>.<random>.tmp` beside their target (same filesystem,
so the rename is atomic) and get the mode an ordinary `open(path, "w")` would give (0666 less
the process umask), not mkstemp's 0600: colleagues on a shared cluster can read the records.
A process killed mid-write leaves its temporary behind; whoever holds the target's lock next
removes it (`remove_stale_temporaries`).
"""

from __future__ import annotations

import glob
import json
import os
import tempfile
from pathlib import Path
from typing import Any


def process_umask() -> int:
    """The process umask, read without changing it (Linux /proc), else by setting it back at once."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _make_temporary(path: Path) -> tuple[int, Path]:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~process_umask())
    return fd, Path(tmp)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    fd, tmp = _make_temporary(path)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode())


def write_json_atomic(path: Path, data: Any) -> None:
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")


def temporary_sibling(path: Path) -> Path:
    """A temp path in the same folder (same filesystem, so os.replace is atomic)."""
    fd, tmp = _make_temporary(path)
    os.close(fd)
    return tmp


def stale_temporaries(path: Path) -> list[Path]:
    """Temporaries of `path` (`.<name>.*.tmp` beside it) left by a process killed mid-write."""
    if not path.parent.is_dir():
        return []
    return sorted(p for p in path.parent.glob(f".{glob.escape(path.name)}.*.tmp") if p.is_file())


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove them; call only while holding the lock that every writer of `path` holds."""
    return _remove(stale_temporaries(path))


def remove_temporaries_in(directory: Path) -> list[Path]:
    """Remove every temporary (`.*.tmp`) in `directory`; only while holding the lock that every
    writer of the folder holds."""
    return _remove(sorted(p for p in directory.glob(".*.tmp") if p.is_file()) if directory.is_dir() else [])


def _remove(temporaries: list[Path]) -> list[Path]:
    for tmp in temporaries:
        tmp.unlink(missing_ok=True)
    return temporaries
