"""How fast the machine runs now, against the plan's run profiles.

A run profile is the mean over every recorded run of an arm, whatever machine made it; when the
machine changes (a faster VM, other work beside the runs) every prediction is off by about the
same factor. The pace is that factor, learnt from the plan's own latest predictions: the
geometric mean of measured / predicted wall over the last PACE_RUNS backtested runs
(wall_backtest.py) that were predicted from their arm's own runs (a borrowed profile's error is
the arm's, not the machine's), of every arm the records hold at the plan's budget, not only the
plan's own (the pace is the machine's). Six: a single run scatters by about 0.4 in log wall (whatever ran
beside it), so six average that down to about 0.17 while still following a change of machine
within one session's runs. With no such run the pace is 1 (the profiles as recorded).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from harness.plan.wall_backtest import WallCheck

PACE_RUNS = 6


@dataclass(frozen=True)
class Pace:
    factor: float  # measured / predicted wall of the latest runs (geometric mean); 1.0 with none
    runs: int  # how many runs it is the mean of; 0: none to judge by

    def said(self) -> str:
        if not self.runs:
            return "no run predicted from its own arm's profile to judge the machine's pace by: wall times at the profiles' means (pace 1.00)"
        return f"the latest {self.runs} run(s) predicted from their own arm's profile took {self.factor:.2f} x their prediction (geometric mean): wall times are the profiles' scaled by it"


def recent_pace(checks: Sequence[WallCheck], before: str | None = None, last: int = PACE_RUNS) -> Pace:
    """The pace of the last `last` of `checks` to finish that were predicted from their own arm's
    runs and, when `before` (ISO) is given, finished before it."""
    kept = [c for c in checks if not c.profile.borrowed and c.run.finished and (before is None or c.run.finished < before)]
    kept = sorted(kept, key=lambda c: c.run.finished)[-last:] if last > 0 else []
    if not kept:
        return Pace(1.0, 0)
    return Pace(math.exp(sum(math.log(c.run.wall_s / c.profile_s) for c in kept) / len(kept)), len(kept))


def pace_checks(sources: list[Path], budget: str) -> list[WallCheck]:
    """The backtest of every arm with runs of `budget` in `sources` (recorded_arms) on a task this
    harness knows, each task's profile as it calibrates it: what `recent_pace` judges the machine by."""
    from harness.plan.records import arm_records, recorded_arms
    from harness.plan.wall_backtest import wall_backtest
    from harness.protocol.budget import get_budget
    from harness.registry import get_task, task_names

    known = set(task_names())
    arms = [(m, t) for m, t in recorded_arms(sources, budget) if t in known]
    tasks = sorted({t for _, t in arms})
    budgets = {t: get_budget(budget, get_task(t)) for t in tasks}
    horizons = {t: b.horizon_for(t, get_task(t).default_horizon) for t, b in budgets.items()}
    found = arm_records(sources, budget, sorted({m for m, _ in arms}), tasks, {t: b.to_dict() for t, b in budgets.items()})
    return wall_backtest({key: found[key] for key in arms}, budgets, horizons)
