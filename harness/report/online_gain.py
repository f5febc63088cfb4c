"""A run's online gain: what online finetuning added to the policy offline pretraining left.

Per run, its final evaluation's success_once rate (its score, summary.json `final_success_once`)
minus its evaluation at 0 env steps (eval.csv's row at env_steps 0: the policy after offline
pretraining, before any online episode), in success points. Paired within each run: the gain is
taken per run, then the mean over runs (seeds) with the report's 95% bootstrap CI over runs
(`statistics.mean_estimate`). A run without an evaluation at 0 env steps has no gain and is left
out of the mean (n says how many counted).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from harness.report.statistics import Estimate, mean_estimate


def step0_evaluations(evals: pd.DataFrame) -> pd.DataFrame:
    """Each run's evaluation at 0 env steps (the first such row), indexed by run_id."""
    rows = evals[evals["env_steps"] == 0]
    return rows.drop_duplicates("run_id", keep="first").set_index("run_id")


def online_gains(runs: pd.DataFrame, evals: pd.DataFrame) -> pd.Series:
    """run_id -> final success_once minus step-0 success_once (fractions; NaN without a step-0 evaluation)."""
    step0 = step0_evaluations(evals)["success_once"]
    initial = runs["run_id"].map(step0).astype(float)
    return pd.Series(runs["final_success"].to_numpy(dtype=float) - initial.to_numpy(dtype=float), index=runs["run_id"].to_numpy(), name="online_gain")


def gain_estimate(gains: np.ndarray | pd.Series, reps: int) -> Estimate | None:
    """Mean online gain in success points over the runs that have one, with its 95% bootstrap CI over
    runs; None when no run has one."""
    values = np.asarray(gains, dtype=float) * 100.0
    return mean_estimate(values[~np.isnan(values)], reps)
