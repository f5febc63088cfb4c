"""Every exit of a process that has the arm's port open stops the arm.

From the moment `SafeArm` opens the port until it closes it, SIGTERM and SIGHUP (and SIGINT where
nothing handles it) raise KeyboardInterrupt in the main thread, unless the process already
handles them (the harness's launchers and job workers turn them into interruptions of their
own). KeyboardInterrupt then unwinds through `SafeArm`'s guards, each of which sends a stop: a
pymycobot call or a wait in progress (`stop_on_failure`), `close()`, and, for an arm still open
when the interpreter exits, the atexit hook. The handler never talks to the serial port itself
(a signal can land while pymycobot holds its lock mid-frame): the stop is sent as the interrupt
unwinds, once the frame in flight has finished. A signal that comes while the first is being
handled is ignored, so the stop is not cut short.

What no handler covers: SIGKILL (`kill -9`, the OOM killer) and a power cut of the computer. The
arm then holds its last target (fresh mode executes the latest command: at most one step's
motion, within the lead limit of the measured pose, remains), with its servos powered.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

_GUARDED = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None), signal.SIGINT) if s is not None)
_previous: dict[int, Any] = {}
_holders = 0
_fired = False


def _interrupt(signum: int, frame: object) -> None:
    global _fired
    if _fired:
        return
    _fired = True
    raise KeyboardInterrupt(f"stopped by {signal.Signals(signum).name}")


def acquire() -> None:
    """Install the handlers (first holder only; nothing off the main thread)."""
    global _holders, _fired
    _holders += 1
    if _holders > 1 or threading.current_thread() is not threading.main_thread():
        return
    _fired = False
    for sig in _GUARDED:
        current = signal.getsignal(sig)
        if current in (signal.SIG_DFL, None):
            _previous[sig] = current
            signal.signal(sig, _interrupt)


def release() -> None:
    """Put back what was there (last holder only)."""
    global _holders
    _holders = max(0, _holders - 1)
    if _holders or threading.current_thread() is not threading.main_thread():
        return
    for sig, previous in list(_previous.items()):
        if signal.getsignal(sig) is _interrupt:
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        del _previous[sig]
