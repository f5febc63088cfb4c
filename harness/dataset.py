"""In-memory offline logs: trajectories of flat observations, actions, rewards, stages."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trajectory:
    observations: np.ndarray  # [T, obs_dim] float32, the observation before each action
    actions: np.ndarray  # [T, act_dim] float32 in [-1, 1]
    rewards: np.ndarray  # [T] float32
    stages: np.ndarray  # [T] int64, info["stage"] after each step
    successes: np.ndarray  # [T] bool, info["success"] after each step
    quality: str = "unknown"  # the quality level that produced it (or the source's filter key)
    reset_seed: int = -1

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def success_once(self) -> bool:
        return bool(self.successes.any())

    @property
    def episode_return(self) -> float:
        return float(self.rewards.sum())


@dataclass
class OfflineDataset:
    trajectories: list[Trajectory]
    obs_dim: int
    act_dim: int
    env_args: dict = field(default_factory=dict)
    path: str = ""
    sha256: str = ""

    @property
    def transitions(self) -> int:
        return sum(len(t) for t in self.trajectories)

    def make_up(self, n_stages: int = 0) -> list[dict]:
        """Per quality level: episodes, success rate (success at any step), mean return/length, and
        the histogram of the furthest stage each episode reached (`max_stage_hist`, episodes per
        stage 0..n-1, n = max(n_stages, highest stage seen + 1))."""
        rows = []
        n = max([int(n_stages)] + [int(t.stages.max()) + 1 for t in self.trajectories if len(t.stages)])
        for level in sorted({t.quality for t in self.trajectories}):
            group = [t for t in self.trajectories if t.quality == level]
            rows.append(
                {
                    "quality": level,
                    "episodes": len(group),
                    "success_rate": float(np.mean([t.success_once for t in group])),
                    "mean_return": float(np.mean([t.episode_return for t in group])),
                    "mean_length": float(np.mean([len(t) for t in group])),
                    "max_stage_hist": np.bincount([int(t.stages.max()) if len(t.stages) else 0 for t in group], minlength=n).tolist(),
                }
            )
        return rows
