"""MuJoCo's own warnings (e.g. "Nan, Inf or huge value in QACC") go into the run folder's
MUJOCO_LOG.TXT, not into whichever directory the user started `harness` from.

MuJoCo (robosuite's simulator) writes warnings through a replaceable C hook whose default
appends to MUJOCO_LOG.TXT in the working directory; `route_mujoco_log` replaces the hook for
this process. It acts only where MuJoCo is already loaded (a robosuite task's check_available
imports it before the run starts): it never imports a simulator a task does not use, and an
import interrupted by a stop signal cannot turn into an ImportError of the run."""

from __future__ import annotations

import sys
from datetime import UTC, datetime
from pathlib import Path

LOG_NAME = "MUJOCO_LOG.TXT"


def route_mujoco_log(folder: Path) -> Path | None:
    """From now on this process's MuJoCo warnings are appended to `folder`/MUJOCO_LOG.TXT
    (None, and nothing changed, when MuJoCo is not loaded)."""
    mujoco = sys.modules.get("mujoco")
    if mujoco is None:
        return None
    log = folder / LOG_NAME

    def warn(message: str) -> None:
        with log.open("a") as handle:
            handle.write(f"{datetime.now(UTC).isoformat(timespec='seconds')} WARNING: {message}\n")

    mujoco.set_mju_user_warning(warn)
    return log
