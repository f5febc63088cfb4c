"""`--acknowledge-stop` of `harness data`, `run` and `sweep`: a real robot's latched safety stop
(e.g. tasks/mycobot/stop_latch.py) is cleared by the operator, who has checked the robot, before
any command moves it again; each cleared stop is printed with its reason."""

from __future__ import annotations

from collections.abc import Iterable

ACKNOWLEDGE_HELP = "clear a latched safety stop of a real robot (printed with its reason) after checking the robot and its surroundings"


def acknowledge_stops(task_names: Iterable[str]) -> None:
    """Each task's hardware forgets its latched safety stop (and says which)."""
    from harness.registry import get_task

    for name in dict.fromkeys(task_names):
        line = get_task(name).acknowledge_stop()
        if line:
            print(line, flush=True)
