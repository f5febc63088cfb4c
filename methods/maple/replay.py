"""The replay of primitive-level transitions (s, k, x, r, s', terminal, discount), numpy arrays;
batches are drawn with torch's global RNG (saved in every checkpoint). `discount` is what the
critic's target multiplies V(s') by: gamma, or gamma^n for a primitive of n low-level steps under
`primitive_reward: smdp`; a checkpoint written before it existed loads with `default_discount`."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from methods.maple.hybrid_sac import Batch


class PrimitiveReplay:
    def __init__(self, capacity: int, obs_dim: int, param_dim: int, default_discount: float = 0.99) -> None:
        self.capacity, self.size, self.next = int(capacity), 0, 0
        self.default_discount = float(default_discount)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.primitive = np.zeros(capacity, np.int64)
        self.params = np.zeros((capacity, param_dim), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.terminal = np.zeros(capacity, np.float32)
        self.discount = np.zeros(capacity, np.float32)

    def add(self, obs: np.ndarray, primitive: int, params: np.ndarray, reward: float, next_obs: np.ndarray, terminal: bool, discount: float) -> None:
        i = self.next
        self.obs[i], self.primitive[i], self.params[i] = obs, primitive, params
        self.reward[i], self.next_obs[i], self.terminal[i], self.discount[i] = reward, next_obs, float(terminal), discount
        self.next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, device: str) -> Batch:
        idx = torch.randint(0, self.size, (batch_size,)).numpy()

        def t(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a[idx], device=device)

        return Batch(t(self.obs), t(self.primitive), t(self.params), t(self.reward), t(self.next_obs), t(self.terminal), t(self.discount))

    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {"size": n, "next": self.next, "capacity": self.capacity} | {k: getattr(self, k)[:n].copy() for k in ("obs", "next_obs", "primitive", "params", "reward", "terminal", "discount")}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.size, self.next = int(state["size"]), int(state["next"])
        for key in ("obs", "next_obs", "primitive", "params", "reward", "terminal"):
            getattr(self, key)[: self.size] = state[key]
        self.discount[: self.size] = state["discount"] if "discount" in state else self.default_discount
