"""`harness bench episode_end`: what the paper's episode end (`end_on_success`, with or without
`success_credit: remaining`) does to a task's offline logs, the returns a DT conditions on, and the
cost of an evaluation, without running a policy.

    harness bench episode_end --set task=nut_assembly --set budget=medium [--set success_rate=0.2]

It loads the task's shared logs of that budget (made first if they are not cached: that runs the
simulator) as recorded, to the horizon, and applies the three episode ends of
harness/protocol/episode_end.py to them in memory. Printed, per setting:

- steps kept: the logs' steps a run trains on (ending on success drops every step after a success);
- G*: the best episode return, which the evaluation's return target is (× eval_target_mult), and
  whether the episode that attains it succeeds;
- inversions: the share of (successful, failed) episode pairs in which the failed one has the
  higher return, i.e. how often return-conditioning ranks a near-miss above a success;
- evaluation steps: env steps of one evaluation episode, from the logs' steps to first success,
  for a policy that succeeds with probability `success_rate` (default: the expert level's rate in
  the logs) as the logs' successful episodes do, relative to running to the horizon.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rich.table import Table

from harness.dataset import OfflineDataset
from harness.errors import UserError
from harness.logs.cache import default_data_dir
from harness.protocol.budget import get_budget
from harness.protocol.episode_end import EpisodeEnd, end_trajectories
from harness.registry import get_task, register_benchmark

SETTINGS = (("horizon", False, "none"), ("on success", True, "none"), ("on success + credit", True, "remaining"))  # default; end_on_success; + success_credit remaining


def inversions(returns: np.ndarray, success: np.ndarray) -> float:
    """The share of (successful, failed) pairs whose failed episode has the higher return (nan without both kinds)."""
    won, lost = returns[success], returns[~success]
    if not len(won) or not len(lost):
        return float("nan")
    return float((lost[None, :] > won[:, None]).mean())


def evaluation_steps(first_success: np.ndarray, horizon: int, success_rate: float) -> float:
    """Expected env steps of an evaluation episode that ends on success, a success coming with
    probability `success_rate` at a step drawn from `first_success` (steps done, 1-based)."""
    mean_first = float(np.mean(first_success)) if len(first_success) else float(horizon)
    return success_rate * mean_first + (1.0 - success_rate) * horizon


def episode_end_rows(dataset: OfflineDataset, horizon: int, max_step_reward: float | None, success_rate: float | None) -> list[dict[str, Any]]:
    """One row per episode-end setting of SETTINGS, from logs recorded to the horizon."""
    whole = dataset.trajectories
    success = np.array([t.success_once for t in whole], dtype=bool)
    firsts = np.array([int(np.argmax(t.successes)) + 1 for t in whole if t.success_once], dtype=np.int64)
    expert = [t for t in whole if t.quality == "expert"]
    rate = float(np.mean([t.success_once for t in expert])) if success_rate is None and expert else float(success_rate or 0.0)
    total = sum(len(t) for t in whole)
    rows = []
    for name, end_on_success, credit in SETTINGS:
        if credit == "remaining" and max_step_reward is None:
            continue
        end = EpisodeEnd(end_on_success, credit, horizon, max_step_reward)
        cut = end_trajectories(dataset, end).trajectories
        returns = np.array([t.episode_return for t in cut], dtype=np.float64)
        best = int(np.argmax(returns))
        rows.append(
            {
                "setting": name,
                "episodes": len(cut),
                "successful": int(success.sum()),
                "steps_kept": sum(len(t) for t in cut) / total,
                "g_star": float(returns[best]),
                "g_star_succeeds": bool(success[best]),
                "g_star_quality": cut[best].quality,
                "inversions": inversions(returns, success),
                "eval_steps": evaluation_steps(firsts, horizon, rate) / horizon if end_on_success else 1.0,
                "success_rate": rate,
                "mean_first_success": float(np.mean(firsts)) if len(firsts) else float("nan"),
            }
        )
    return rows


def episode_end_table(task: str = "nut_assembly", budget: str = "medium", success_rate: float | None = None) -> tuple[Table, list[dict[str, Any]]]:
    from harness.runner import load_run_dataset

    task_obj = get_task(task)
    budget_obj = get_budget(budget, task_obj)
    if success_rate is not None and not 0.0 <= float(success_rate) <= 1.0:
        raise UserError(f"--set success_rate={success_rate!r} is invalid (valid: a number in [0, 1])")
    task_obj.check_available()
    horizon = budget_obj.horizon_for(task_obj.name, task_obj.default_horizon)
    data_dir = Path(os.environ["HARNESS_DATA_DIR"]) if os.environ.get("HARNESS_DATA_DIR") else default_data_dir()
    # the logs as recorded (to the horizon), whatever the profile's own episode end
    dataset = load_run_dataset(task_obj, budget_obj.with_fields(end_on_success=False, success_credit="none"), data_dir, None)
    rows = episode_end_rows(dataset, horizon, task_obj.max_step_reward, None if success_rate is None else float(success_rate))
    table = Table(title=f"episode end on {task} logs ({budget}: {rows[0]['episodes']} episodes, {rows[0]['successful']} successful, horizon {horizon}, first success at step {rows[0]['mean_first_success']:.0f} on average); eval steps at success rate {rows[0]['success_rate']:.2f}")
    for column in ("episode end", "steps kept", "G*", "G* episode", "inversions", "eval steps"):
        table.add_column(column, justify="left" if column == "episode end" else "right")
    for row in rows:
        episode = f"{row['g_star_quality']} {'success' if row['g_star_succeeds'] else 'failure'}"
        table.add_row(row["setting"], f"{row['steps_kept']:.2f}", f"{row['g_star']:.1f}", episode, f"{row['inversions']:.3f}", f"{row['eval_steps']:.2f}")
    return table, rows


@register_benchmark("episode_end")
def run(console_print: Callable[..., Any] = print, task: str = "nut_assembly", budget: str = "medium", success_rate: Any = None) -> list[dict[str, Any]]:
    """`harness bench episode_end --set task=T --set budget=B [--set success_rate=p]`."""
    table, rows = episode_end_table(task, budget, None if success_rate is None else float(success_rate))
    console_print(table)
    return rows
