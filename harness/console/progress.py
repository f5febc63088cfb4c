"""Progress bars with an ETA (rich), silenced when a launcher runs many jobs at once.

On a terminal: rich's live bars. When stdout is not a terminal (a log file, a pipe, a Slurm
job's output), rich would print each bar once, cut to the console width (`successes 32 0… ETA
0…`); there `PlainProgress` prints plain, complete lines instead: one when a task starts, one
each time it passes another tenth of its total, and one when it ends. Its ETA extrapolates the
rate since the bar last stood still at its first value: a resumed run's bar starts at its
checkpoint's count and an online bar waits at 0 through the offline phase, and neither wait nor
the steps done before the resume count as speed."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import timedelta
from typing import Any, TextIO

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


def progress_enabled() -> bool:
    return os.environ.get("HARNESS_QUIET", "") not in ("1", "true")


@dataclass
class _PlainTask:
    description: str
    total: float
    info: str
    visible: bool
    completed: float = 0.0
    started: float = 0.0
    printed_tenth: int = -1
    finished: bool = False
    base: float | None = None           # the first value the bar showed (a resumed run's checkpoint count)
    base_time: float = 0.0              # the last moment the bar still stood at `base`


class PlainProgress:
    """The part of rich.progress.Progress the harness uses, as plain lines on a stream."""

    def __init__(self, stream: TextIO | None = None, disable: bool = False) -> None:
        self.stream = stream or sys.stdout
        self.disable = disable
        self._tasks: dict[int, _PlainTask] = {}

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        for task in self._tasks.values():
            if not task.finished:
                self._print(task)

    def add_task(self, description: str, total: float | None = 100.0, info: str = "", visible: bool = True, **_: Any) -> int:
        task_id = len(self._tasks)
        self._tasks[task_id] = _PlainTask(description, float(total or 0), info, visible, started=time.monotonic())
        self._maybe_print(self._tasks[task_id])
        return task_id

    def advance(self, task_id: int, advance: float = 1) -> None:
        task = self._tasks[task_id]
        if task.base is None:                      # counted from where the bar was added
            task.base, task.base_time = task.completed, task.started
        self.update(task_id, advance=advance)

    def update(self, task_id: int, *, completed: float | None = None, advance: float | None = None, total: float | None = None, info: str | None = None, visible: bool | None = None, **_: Any) -> None:
        task = self._tasks[task_id]
        if total is not None:
            task.total = float(total)
        if completed is not None:
            task.completed = float(completed)
        if advance:
            task.completed += float(advance)
        if info is not None:
            task.info = info
        if visible is not None:
            task.visible = visible
        if task.base is None or task.completed == task.base:
            task.base, task.base_time = task.completed, time.monotonic()
        self._maybe_print(task)

    def _maybe_print(self, task: _PlainTask) -> None:
        tenth = int(10 * task.completed / task.total) if task.total else 10
        if tenth > task.printed_tenth:
            task.printed_tenth = tenth
            self._print(task)

    def _print(self, task: _PlainTask) -> None:
        if self.disable or not task.visible:
            return
        now = time.monotonic()
        elapsed = now - task.started
        done = task.total > 0 and task.completed >= task.total
        task.finished = done
        line = f"{task.description}: {task.completed:g}/{task.total:g}"
        line += f" ({100 * task.completed / task.total:.0f}%)" if task.total else ""
        line += f", {task.info}" if task.info else ""
        line += f", elapsed {timedelta(seconds=round(elapsed))}"
        moved = task.completed - task.base if task.base is not None else 0.0
        if moved > 0 and task.completed < task.total:
            rate = moved / max(now - task.base_time, 1e-9)
            line += f", ETA {timedelta(seconds=round((task.total - task.completed) / rate))}"
        print(line, file=self.stream, flush=True)


@contextmanager
def progress_bar() -> Iterator[Progress | PlainProgress]:
    if not sys.stdout.isatty():
        with PlainProgress(disable=not progress_enabled()) as plain:
            yield plain
        return
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        disable=not progress_enabled(),
        transient=False,
    )
    with progress:
        yield progress
