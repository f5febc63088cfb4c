"""Transitions as flat vectors x = [s, a, r, s', done], each dimension z-scored on the real data.

`done` (the last dimension) is not normalised; generated transitions have it thresholded at 0.5
and their actions clipped to [-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STD_FLOOR = 1e-6  # constant dimensions (e.g. a fixed object coordinate) keep scale 1


@dataclass
class Transitions:
    obs: np.ndarray  # [N, obs_dim] float32
    actions: np.ndarray  # [N, act_dim]
    rewards: np.ndarray  # [N]
    next_obs: np.ndarray  # [N, obs_dim]
    dones: np.ndarray  # [N] in {0, 1}: a real terminal state (not a time-limit truncation)

    def __len__(self) -> int:
        return len(self.obs)

    def flat(self) -> np.ndarray:
        return np.concatenate([self.obs, self.actions, self.rewards[:, None], self.next_obs, self.dones[:, None]], axis=1).astype(np.float32)

    @classmethod
    def from_flat(cls, x: np.ndarray, obs_dim: int, act_dim: int) -> Transitions:
        a, r = obs_dim, obs_dim + act_dim
        return cls(x[:, :a], x[:, a:r], x[:, r], x[:, r + 1 : r + 1 + obs_dim], x[:, -1])


@dataclass
class TransitionNormalizer:
    mean: np.ndarray  # [d]; the done dimension has mean 0, std 1
    std: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray) -> TransitionNormalizer:
        mean, std = x.mean(axis=0), x.std(axis=0)
        std = np.where(std < STD_FLOOR, 1.0, std)
        mean[-1], std[-1] = 0.0, 1.0
        return cls(mean.astype(np.float32), std.astype(np.float32))

    def normalize(self, x: np.ndarray) -> np.ndarray:
        return ((x - self.mean) / self.std).astype(np.float32)

    def denormalize(self, z: np.ndarray) -> np.ndarray:
        return (z * self.std + self.mean).astype(np.float32)


def to_valid_transitions(x: np.ndarray, obs_dim: int, act_dim: int) -> Transitions:
    """Generated (denormalised) vectors as transitions: actions clipped to [-1, 1], done in {0, 1}."""
    t = Transitions.from_flat(x, obs_dim, act_dim)
    return Transitions(t.obs.copy(), np.clip(t.actions, -1.0, 1.0), t.rewards.copy(), t.next_obs.copy(), (t.dones > 0.5).astype(np.float32))


def transitions_from_trajectories(trajectories: list) -> Transitions:
    """The shared offline logs as transitions, as the replay buffer holds them (each episode's
    first T - 1 steps, done 0: a logged episode ends at its time limit)."""
    parts = [(t.observations[:-1], t.actions[:-1], t.rewards[:-1], t.observations[1:]) for t in trajectories if len(t) > 1]
    obs, actions, rewards, next_obs = (np.concatenate(p).astype(np.float32) for p in zip(*parts, strict=True))
    return Transitions(obs, actions, rewards, next_obs, np.zeros(len(obs), np.float32))
