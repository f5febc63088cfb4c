"""PlainProgress's lines (stdout not a terminal): the ETA extrapolates the rate of this process's
own progress, so a resumed run's checkpoint count and an online bar's wait through the offline
phase do not count as speed."""

from __future__ import annotations

import io

import pytest

from harness.console import progress as progress_module
from harness.console.progress import PlainProgress


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> Clock:
    fake = Clock()
    monkeypatch.setattr(progress_module.time, "monotonic", fake)
    return fake


def _last(stream: io.StringIO) -> str:
    return stream.getvalue().strip().splitlines()[-1]


def _bar(description: str, total: int, info: str) -> tuple[io.StringIO, PlainProgress, int]:
    """A plain progress printer on a string stream, with one task added at the clock's now."""
    out = io.StringIO()
    bar = PlainProgress(stream=out)
    return out, bar, bar.add_task(description, total=total, info=info)


def test_a_fresh_bar_extrapolates_its_rate_from_its_first_reported_count(clock: Clock) -> None:
    out, bar, task = _bar("dt offline", 101, "grad steps")
    clock.now += 2
    bar.update(task, completed=1)                       # the runner's first report: after one step
    clock.now += 20
    bar.update(task, completed=21)                      # 20 steps in 20 s: 80 left take 80 s
    assert _last(out) == "dt offline: 21/101 (21%), grad steps, elapsed 0:00:22, ETA 0:01:20"


def test_a_resumed_bar_counts_only_the_steps_since_the_resume(clock: Clock) -> None:
    out, bar, task = _bar("sac online", 100_000, "env steps")
    clock.now += 2
    bar.update(task, completed=68_800)                  # the checkpoint's count, restored at once
    clock.now += 100
    bar.update(task, completed=70_000)                  # 1,200 steps in 100 s: 30,000 left take 2,500 s
    assert _last(out) == "sac online: 70000/100000 (70%), env steps, elapsed 0:01:42, ETA 0:41:40"


def test_an_online_bar_that_waited_at_zero_counts_from_when_it_moved(clock: Clock) -> None:
    out, bar, task = _bar("e2dt online", 6000, "env steps")
    for _ in range(10):                                 # the offline phase: the bar sits at 0 for 600 s
        clock.now += 60
        bar.update(task, completed=0)
    clock.now += 60
    bar.update(task, completed=600)                     # 600 steps in 60 s: 5,400 left take 540 s
    assert _last(out) == "e2dt online: 600/6000 (10%), env steps, elapsed 0:11:00, ETA 0:09:00"


def test_advance_counts_from_where_the_bar_was_added(clock: Clock) -> None:
    out, bar, task = _bar("logs", 10, "episodes")
    clock.now += 30
    bar.advance(task)                                   # one episode in 30 s: 9 left take 270 s
    assert _last(out) == "logs: 1/10 (10%), episodes, elapsed 0:00:30, ETA 0:04:30"
    clock.now += 30
    bar.advance(task)
    assert _last(out) == "logs: 2/10 (20%), episodes, elapsed 0:01:00, ETA 0:04:00"


def test_a_finished_bar_has_no_eta_and_a_bar_that_never_moved_has_none(clock: Clock) -> None:
    out = io.StringIO()
    with PlainProgress(stream=out) as bar:
        done = bar.add_task("offline", total=5, info="grad steps")
        idle = bar.add_task("online", total=5, info="env steps")
        clock.now += 10
        bar.update(done, completed=5)
        bar.update(idle, completed=0)
    lines = out.getvalue().strip().splitlines()
    assert "offline: 5/5 (100%), grad steps, elapsed 0:00:10" in lines
    assert lines[-1] == "online: 0/5 (0%), env steps, elapsed 0:00:10"
    assert not any("ETA" in line for line in lines)
