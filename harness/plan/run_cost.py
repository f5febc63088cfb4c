"""Wall time of a planned grid, from the run profiles the records hold (harness/plan/records.py).

A run of a method on a task with `final` final-evaluation episodes takes, on average over the
records' runs, offline + online + (seconds per evaluation episode) x (episodes of the budget's
earlier evaluations + final). The grid's runs (methods x tasks x seeds) go to N workers longest
first, each to the worker free soonest (LPT scheduling); the grid's wall time is the last to end.
The per-run times are those recorded, with whatever ran beside them then (the reference
benchmark's: two runs at a time on 2 cores).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from harness.plan.records import PlanRun
from harness.protocol.budget import Budget


@dataclass(frozen=True)
class RunProfile:
    offline_s: float
    online_s: float
    eval_s_per_episode: float
    runs: int  # the records' runs it is the mean of

    def wall_s(self, budget: Budget, final: int) -> float:
        """One run's wall time with `final` episodes in its last evaluation."""
        earlier = (len(budget.eval_points()) - 1) * budget.eval_episodes
        return self.offline_s + self.online_s + self.eval_s_per_episode * (earlier + final)


def run_profile(runs: list[PlanRun]) -> RunProfile | None:
    """The mean profile of the runs that have one; None without any."""
    kept = [r for r in runs if r.has_profile]
    if not kept:
        return None
    return RunProfile(float(np.mean([r.offline_s for r in kept])), float(np.mean([r.online_s for r in kept])), float(np.mean([r.eval_s_per_episode for r in kept])), len(kept))


def makespan(durations: list[float], workers: int) -> float:
    """Wall time of running `durations` on `workers` workers, longest first, each to the worker free soonest."""
    free = [0.0] * max(1, workers)
    for duration in sorted(durations, reverse=True):
        heapq.heapreplace(free, free[0] + duration)
    return max(free)


def format_duration(seconds: float) -> str:
    """`196 s`, `12 min`, `3.4 h`, `2.1 days`."""
    if seconds < 600:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"
