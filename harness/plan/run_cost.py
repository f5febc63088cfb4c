"""Wall time of a planned grid, from the run profiles the records hold (harness/plan/records.py).

A run of a method on a task with `final` final-evaluation episodes takes offline + online +
(seconds per evaluation episode) x (episodes of the budget's earlier evaluations + final), its
profile; the plan's profiles are the records' runs at one machine's speed (machine_speed.py).
The grid's runs (methods x tasks x seeds) go to N workers longest first, each to the worker free
soonest (LPT scheduling); the grid's wall time is the last to end. The per-run times are those
recorded, with whatever ran beside them then (the reference benchmark's: two runs at a time on
2 cores).

An arm of the plan without a profile of its own borrows one (`borrow_missing`), so that a grid of
new arms still gets a wall time: a `--set` variant (method[key=value,...]) first from its method
on the same task, any arm from the same method on the plan's other tasks (the
seconds an evaluation episode scaled by the ratio of the tasks' horizons; offline and online
seconds as recorded), else the mean of the other methods on the same task, else the mean of every
arm that has its own, scaled the same way; it says which. Without any profile it stays unknown.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, replace

import numpy as np

from harness.plan.records import PlanRun
from harness.protocol.budget import Budget
from harness.report.layout import base_method


@dataclass(frozen=True)
class RunProfile:
    offline_s: float
    online_s: float
    eval_s_per_episode: float
    runs: int  # the records' runs it is the mean of
    borrowed: str = ""  # "": the arm's own records; else where it was borrowed from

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


def _mean(profiles: list[RunProfile], borrowed: str) -> RunProfile:
    return RunProfile(
        float(np.mean([p.offline_s for p in profiles])),
        float(np.mean([p.online_s for p in profiles])),
        float(np.mean([p.eval_s_per_episode for p in profiles])),
        sum(p.runs for p in profiles),
        borrowed,
    )


def _rescaled(q: RunProfile, from_horizon: int, to_horizon: int) -> RunProfile:
    """`q` with its evaluation seconds an episode scaled from one task's horizon to another's."""
    return RunProfile(q.offline_s, q.online_s, q.eval_s_per_episode * to_horizon / from_horizon, q.runs)


def borrow_missing(profiles: dict[tuple[str, str], RunProfile | None], horizons: dict[str, int]) -> dict[tuple[str, str], RunProfile | None]:
    """Every (method, task) arm's profile: its own, else borrowed (module docstring), else None."""
    own = {key: p for key, p in profiles.items() if p is not None}
    filled: dict[tuple[str, str], RunProfile | None] = {}
    for (method, task), p in profiles.items():
        if p is not None:
            filled[(method, task)] = p
            continue
        base = base_method(method)
        if base != method and (base, task) in own:
            filled[(method, task)] = replace(own[(base, task)], borrowed=f"{base} on {task}, its method without --set")
            continue
        same_method = sorted((t, q) for (m, t), q in own.items() if m == method)
        same_task = sorted((m, q) for (m, t), q in own.items() if t == task)
        if same_method:
            scaled = [_rescaled(q, horizons[t], horizons[task]) for t, q in same_method]
            where = ", ".join(f"{t} (horizon {horizons[t]})" for t, _ in same_method)
            filled[(method, task)] = _mean(scaled, f"{method} on {where}, evaluation scaled to horizon {horizons[task]}")
        elif same_task:
            filled[(method, task)] = _mean([q for _, q in same_task], f"the mean of {', '.join(m for m, _ in same_task)} on {task}")
        elif own:
            scaled = [_rescaled(q, horizons[t], horizons[task]) for (m, t), q in sorted(own.items())]
            filled[(method, task)] = _mean(scaled, f"the mean of every arm with a profile, evaluation scaled to horizon {horizons[task]}")
        else:
            filled[(method, task)] = None
    return filled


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
