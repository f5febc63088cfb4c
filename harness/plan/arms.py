"""Each method's two-level model on each task (report/power.py), from its records or from the prior.

With at least two finished runs of the budget (harness/plan/records.py) the model's components
come from them by moments (`two_level`: mean, between-seed variance, episode variance); with
fewer, from PRIOR: a mean success of 0.5 (the largest episode variance, 0.25) and a between-seed
sd of 10 points (the reference benchmark's methods on nut_assembly at medium range from 0 to 7.5
points; v1's reports/reference-2026-12-15/tables/headline_detectable.md), which errs on the side of more seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.plan.records import ArmRecords
from harness.report.power import TwoLevel, two_level

PRIOR_MEAN = 0.5
PRIOR_BETWEEN_SD = 0.10
PRIOR = TwoLevel(PRIOR_MEAN, PRIOR_BETWEEN_SD**2, PRIOR_MEAN * (1 - PRIOR_MEAN) - PRIOR_BETWEEN_SD**2, 0, math.nan)


@dataclass(frozen=True)
class Arm:
    method: str
    task: str
    model: TwoLevel
    said: str  # where the model comes from, in words


def arm(method: str, task: str, records: ArmRecords, budget: str) -> Arm:
    runs = records.variance_runs
    if len(runs) < 2:
        why = f"{len(runs)} finished run" if runs else "no finished runs"
        if records.other_protocol:
            why += f" under today's budget fields; {records.other_protocol} under other fields left out"
        return Arm(method, task, PRIOR, f"prior ({why} at {budget}): mean {100 * PRIOR_MEAN:.0f}%, between-seed sd {100 * PRIOR_BETWEEN_SD:.0f} points")
    model = two_level(np.array([r.final_success for r in runs]), np.array([r.final_episodes for r in runs]))
    seeds = f"{model.seeds} seeds" + ("" if model.seed_level else f" x {model.episodes:.0f} final episodes")
    spread = "seed sd (no episode counts: taken as is for every episode count)" if model.seed_level else "between-seed sd"
    return Arm(method, task, model, f"mean {100 * model.mean:.1f}%, {spread} {100 * math.sqrt(model.between):.1f} points, {seeds}, from {runs[0].source}")
