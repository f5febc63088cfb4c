"""Fixed-length segments of the offline logs: every window of h consecutive steps of an episode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.dataset import Trajectory


@dataclass
class Segments:
    observations: np.ndarray  # [N, h, obs_dim]
    actions: np.ndarray  # [N, h, act_dim]

    def __len__(self) -> int:
        return len(self.observations)


def cut_segments(trajectories: list[Trajectory], h: int) -> Segments:
    """All windows of h steps (stride 1) of every episode at least h steps long."""
    obs, act = [], []
    for t in trajectories:
        for start in range(len(t) - h + 1):
            obs.append(t.observations[start : start + h])
            act.append(t.actions[start : start + h])
    if not obs:
        raise ValueError(f"no offline episode is {h} steps long: no skill segments")
    return Segments(np.asarray(obs, dtype=np.float32), np.asarray(act, dtype=np.float32))
