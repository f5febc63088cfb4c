"""SB3's replay buffer plus a synthetic store: every batch is `real_ratio` real, the rest synthetic.

The real part is SB3's own ReplayBuffer (offline logs + online transitions; only these are the
diffusion model's training data and only online ones count as env steps). The synthetic store
is replaced wholesale at each refill. The synthetic store is part of the buffer's state, so a
checkpoint's replay file (methods/her/sb3_state.py) restores both; `Transitions` is allow-listed
for checkpoints (it holds arrays only).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples

from harness.records.checkpoint_file import allow_in_checkpoints
from methods.synther.normalizer import Transitions

allow_in_checkpoints(Transitions)


class MixedReplayBuffer(ReplayBuffer):
    def __init__(self, *args: Any, real_ratio: float = 0.5, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.real_ratio = float(real_ratio)
        self.synthetic: Transitions | None = None

    def real_size(self) -> int:
        return self.buffer_size if self.full else self.pos

    def real_transitions(self) -> Transitions:
        """Every real transition stored (n_envs = 1), `done` the true terminal flag (not a timeout)."""
        n = self.real_size()
        dones = self.dones[:n, 0] * (1 - self.timeouts[:n, 0])
        return Transitions(self.observations[:n, 0].astype(np.float32), self.actions[:n, 0].astype(np.float32), self.rewards[:n, 0].astype(np.float32), self.next_observations[:n, 0].astype(np.float32), dones.astype(np.float32))

    def set_synthetic(self, synthetic: Transitions) -> None:
        self.synthetic = synthetic

    def real_count(self, batch_size: int) -> int:
        return batch_size if self.synthetic is None else int(round(batch_size * self.real_ratio))

    def sample(self, batch_size: int, env: Any = None) -> ReplayBufferSamples:
        n_real = self.real_count(batch_size)
        real = super().sample(n_real, env)
        if n_real == batch_size:
            return real
        syn = self.synthetic
        assert syn is not None
        idx = np.random.randint(0, len(syn), size=batch_size - n_real)
        fake = (syn.obs[idx], syn.actions[idx], syn.next_obs[idx], syn.dones[idx, None], syn.rewards[idx, None])
        parts = [torch.cat([r, self.to_torch(f).to(r.dtype)]) for r, f in zip((real.observations, real.actions, real.next_observations, real.dones, real.rewards), fake, strict=True)]
        return ReplayBufferSamples(*parts)
