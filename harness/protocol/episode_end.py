"""The protocol's episode end: at the horizon only (the default), or also at the first success.

A task's env follows the task contract (harness/task_api.py): success does not end an episode,
`truncated` comes at the horizon. The budget fields `end_on_success` and `success_credit`
(harness/protocol/budgets.yaml) make the harness end an episode at its first step whose
`info["success"]` is True, the same way for every method of a comparison:

- the training env (`TrainContext.make_env`, harness/method_api.py) returns `terminated=True`
  at that step and refuses a further step before `reset()`;
- both evaluators (harness/protocol/evaluation.py, harness/protocol/vector_evaluation.py) stop the episode at
  that step themselves, so a task's own vector env (`Task.make_vector_env`) needs no change;
- the offline logs a run loads are cut after their first success step (`end_trajectories`).

`success_credit: remaining` adds `max_step_reward · (horizon - t)` to the reward of that step,
t being the steps done in the episode including it: the return of an absorbing success state
that earns the task's per-step reward bound until the horizon. Since no step earns more than
that bound, an episode that ends at its success gets at least the return of any continuation of
it to the horizon: under shaped rewards, succeeding early never scores less than hovering near
the goal for the rest of the horizon would have (without the credit, ending on success forfeits
the shaped reward of the remaining steps). It does not rank different episodes beyond that: one
that collected less shaped reward before its success can still score below a near-miss.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from harness.dataset import OfflineDataset, Trajectory
from harness.errors import UserError
from harness.protocol.budget import Budget


@dataclass(frozen=True)
class EpisodeEnd:
    """When an episode ends besides the horizon, and the credit of a success that ends it."""

    end_on_success: bool = False
    success_credit: str = "none"  # one of harness.protocol.budget.SUCCESS_CREDITS
    horizon: int = 0
    max_step_reward: float | None = None

    @classmethod
    def from_budget(cls, budget: Budget, horizon: int, max_step_reward: float | None) -> EpisodeEnd:
        """The budget's episode end at a run's horizon, for a task whose per-step reward bound is
        `max_step_reward` (None: unknown, which `success_credit: remaining` cannot use: UserError)."""
        end = cls(bool(budget.end_on_success), str(budget.success_credit), int(horizon), None if max_step_reward is None else float(max_step_reward))
        if end.success_credit == "remaining" and end.max_step_reward is None:
            raise UserError(f"budget {budget.name!r}: success_credit 'remaining' needs the task's max_step_reward, and the task has none (valid for it: success_credit none)")
        return end

    def ends(self, success: Any) -> Any:
        """Whether a step with this `info["success"]` ends its episode (a bool, or per row of an array)."""
        if isinstance(success, np.ndarray):
            return success.astype(bool) & self.end_on_success
        return bool(success) and self.end_on_success

    def credit(self, steps: Any) -> Any:
        """The reward added to the step that ends an episode on success, `steps` being the steps
        done in the episode including it (an int, or an array of them): max_step_reward ·
        (horizon - steps), never below 0 (a user's logs may be longer than the run's horizon)."""
        if self.success_credit != "remaining":
            return np.zeros(np.shape(steps)) if isinstance(steps, np.ndarray) else 0.0
        remaining = np.maximum(self.horizon - np.asarray(steps, dtype=np.float64), 0.0)
        value = float(self.max_step_reward or 0.0) * remaining
        return value if isinstance(steps, np.ndarray) else float(value)


def check_episode_end(budget: Budget, task: Any) -> None:
    """A budget with `success_credit: remaining` on a task without `max_step_reward` -> UserError
    naming both (checked before any file of a run is written)."""
    if budget.success_credit == "remaining" and getattr(task, "max_step_reward", None) is None:
        raise UserError(f"budget {budget.name!r}: success_credit 'remaining' needs the task's max_step_reward, and task {task.name!r} has none (valid for it: success_credit none)")


def end_trajectory(trajectory: Trajectory, end: EpisodeEnd) -> Trajectory:
    """The trajectory as if it had been recorded under `end`: cut after its first success step,
    whose reward gets the credit; unchanged if it never succeeds or `end` is off."""
    if not end.end_on_success or not trajectory.success_once:
        return trajectory
    steps = int(np.argmax(trajectory.successes)) + 1
    rewards = np.array(trajectory.rewards[:steps], dtype=trajectory.rewards.dtype)
    rewards[-1] += end.credit(steps)
    return replace(
        trajectory,
        observations=trajectory.observations[:steps],
        actions=trajectory.actions[:steps],
        rewards=rewards,
        stages=trajectory.stages[:steps],
        successes=trajectory.successes[:steps],
    )


def end_trajectories(dataset: OfflineDataset, end: EpisodeEnd) -> OfflineDataset:
    """The run's offline logs under the protocol's episode end (`end_trajectory` on each).

    The HDF5 files are recorded to the horizon and are shared by both settings: the same cached
    file (same name, checksum and sha256 in config.json) serves runs with and without
    `end_on_success`, and the cut is made here, in memory, when a run loads it."""
    if not end.end_on_success:
        return dataset
    return replace(dataset, trajectories=[end_trajectory(t, end) for t in dataset.trajectories])
