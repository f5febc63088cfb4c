"""Observation standardisation with statistics from the offline logs (fixed for a run).
Image pixels (the tail of an rgbd observation) are not standardised."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from harness.dataset import OfflineDataset


@dataclass
class ObsNormalizer:
    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def from_dataset(cls, dataset: OfflineDataset, image_size: int = 0, eps: float = 1e-3) -> ObsNormalizer:
        """Per-dimension mean/std; the last `image_size` numbers (image pixels, already in
        [0, 1]) are left as they are (mean 0, std 1)."""
        keep = dataset.obs_dim - image_size
        obs = np.concatenate([t.observations[:, :keep] for t in dataset.trajectories], axis=0)
        mean = np.zeros(dataset.obs_dim, dtype=np.float32)
        std = np.ones(dataset.obs_dim, dtype=np.float32)
        mean[:keep], std[:keep] = obs.mean(axis=0), obs.std(axis=0) + eps
        return cls(mean, std)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return ((obs - self.mean) / self.std).astype(np.float32)

    def torch(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - torch.as_tensor(self.mean, device=obs.device)) / torch.as_tensor(self.std, device=obs.device)

    def state_dict(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean, "std": self.std}

    @classmethod
    def from_state_dict(cls, state: dict[str, np.ndarray]) -> ObsNormalizer:
        return cls(state["mean"], state["std"])
