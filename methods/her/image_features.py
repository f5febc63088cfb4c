"""SB3 features extractor for image observations: the harness CNN (methods/obs_encoder.py) in
front of SAC's actor and critic MLPs when the task has an `image_shape` (rgbd), so SAC sees
the same encoder design as the DT and BC instead of a 65k-wide first linear layer."""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from methods.obs_encoder import ImageObsEncoder

IMAGE_FEATURES_DIM = 256


class ImageFeatures(BaseFeaturesExtractor):
    def __init__(self, observation_space: gym.spaces.Box, image_shape: tuple[int, int, int], features_dim: int = IMAGE_FEATURES_DIM) -> None:
        super().__init__(observation_space, features_dim)
        self.encoder = ImageObsEncoder(int(observation_space.shape[0]), tuple(image_shape), features_dim)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.encoder(observations))
