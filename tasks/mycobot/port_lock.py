"""One commander per arm: an exclusive, non-blocking lock per serial port, held by the `SafeArm`
that drives it for as long as it is open.

The lock is `fcntl.flock` on `<state dir>/<port key>.lock`, where the port key is the port's
resolved path (`/dev/serial/by-id/...` and the `/dev/ttyUSB0` it points to are one arm) with
`/` written as `_`, and the state dir is `$HARNESS_MYCOBOT_STATE_DIR`, else
`$XDG_STATE_HOME/harness/mycobot` (`~/.local/state/harness/mycobot`). `flock` locks belong to an
open file, so a second process, and a second `SafeArm` in the same process, both fail to take it:
one line (UserError) naming the holder's pid, which the holder writes into the file. The kernel
drops the lock when its holder exits, however it exits (SIGKILL included): no stale lock.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from harness.errors import UserError

STATE_DIR_ENV = "HARNESS_MYCOBOT_STATE_DIR"


def state_dir() -> Path:
    if os.environ.get(STATE_DIR_ENV):
        return Path(os.environ[STATE_DIR_ENV])
    base = Path(os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state")
    return base / "harness" / "mycobot"


def port_file(port: str, suffix: str) -> Path:
    """`<state dir>/<port key><suffix>`: the files that belong to the arm on `port`."""
    key = os.path.realpath(port) if "://" not in port else port
    return state_dir() / (key.strip("/").replace("/", "_").replace(":", "_") + suffix)


class PortLock:
    """Held while open; `release()` (or the process's exit) frees it."""

    def __init__(self, port: str) -> None:
        self.path = port_file(port, ".lock")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("a+")
        except OSError as exc:
            raise UserError(f"cannot create the myCobot port lock {self.path} ({exc}); set ${STATE_DIR_ENV} to a writable folder") from None
        try:
            fcntl.flock(self._file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._file.seek(0)
            holder = self._file.read().strip() or "unknown"
            self._file.close()
            raise UserError(
                f"myCobot port {port!r} is already driven by pid {holder} (lock {self.path}): one process and one environment command the arm at a time; wait for it to finish or stop it"
            ) from None
        self._file.seek(0)
        self._file.truncate()
        self._file.write(str(os.getpid()))
        self._file.flush()

    def release(self) -> None:
        if not self._file.closed:
            self._file.seek(0)
            self._file.truncate()
            fcntl.flock(self._file, fcntl.LOCK_UN)
            self._file.close()
