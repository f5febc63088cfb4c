"""A safety stop latches: `SafeArm.stop` writes `<state dir>/<port key>.stopped.json` (the reason,
when, the pid and command that were running; tasks/mycobot/port_lock.py says where), and until the
operator acknowledges it (`harness run ... --acknowledge-stop`, or `harness data ...
--acknowledge-stop`, which print it and remove the file) every command that would move the arm on
that port refuses to start with one line saying why the last stop happened. A read-only connection
(`harness run --dry-run`) still works and prints the latched stop.

Operator stops (Ctrl-C, SIGTERM) stop the arm but do not latch: the operator knows why.
"""

from __future__ import annotations

import json
import os
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from harness.errors import UserError
from harness.records.atomic_files import write_json_atomic
from tasks.mycobot.port_lock import port_file


def latch_path(port: str) -> Path:
    return port_file(port, ".stopped.json")


def latch(port: str, reason: str) -> None:
    """Record the stop (best effort: a stop must never fail for a file it cannot write)."""
    record = {"port": port, "reason": reason, "at": datetime.now(UTC).isoformat(timespec="seconds"), "pid": os.getpid(), "command": " ".join(sys.argv)}
    try:
        write_json_atomic(latch_path(port), record)
    except OSError:
        pass


def latched(port: str) -> dict[str, Any] | None:
    """The latched stop of the arm on `port`, or None. An unreadable latch file counts as a stop."""
    path = latch_path(port)
    if not path.exists():
        return None
    try:
        record = json.loads(path.read_text())
        return record if isinstance(record, dict) else {"reason": f"unreadable latch file {path}"}
    except (OSError, ValueError):
        return {"reason": f"unreadable latch file {path}"}


def describe(record: dict[str, Any]) -> str:
    return f"stopped for safety at {record.get('at', '?')} (pid {record.get('pid', '?')}): {record.get('reason', '?')}"


def refuse_if_latched(port: str) -> None:
    record = latched(port)
    if record is not None:
        raise UserError(
            f"the myCobot on {port} was {describe(record)}; check the arm and its surroundings, then rerun with --acknowledge-stop (latch {latch_path(port)})"
        )


def acknowledge(port: str) -> str | None:
    """Remove the latch; the line saying what was acknowledged, or None when nothing was latched."""
    record = latched(port)
    if record is None:
        return None
    latch_path(port).unlink(missing_ok=True)
    return f"acknowledged: the myCobot on {port} was {describe(record)}"
