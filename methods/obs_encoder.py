"""Observation encoders shared by the learners: flat vector -> feature vector.

Vector observations get one linear layer. Image observations (a task with `image_shape`,
e.g. ManiSkill's `--obs-mode rgbd`: the flat vector is proprioception first, then one
(C, H, W) image flattened C-order, see tasks/maniskill/README.md) get a small CNN on the image plus
a linear layer on the proprioception, summed (= one linear layer on their concatenation).

The CNN is the Nature-DQN layout (kernels 8/4/3, strides 4/2/1) with fewer channels
(16/32/32): about 7 M multiply-adds per 128x128 image, so a DT batch of 32 windows x 20 steps
stays within a CPU's reach. For the DT, this encoder is the *state-token embedding*: E²DT's
z(w) is still the transformer's own hidden state after it, never raw pixels.
"""

from __future__ import annotations

import math

import torch
from torch import nn

CNN_CHANNELS = (16, 32, 32)
CNN_KERNELS = (8, 4, 3)
CNN_STRIDES = (4, 2, 1)


class ImageObsEncoder(nn.Module):
    """[..., proprio + C*H*W] -> [..., out_dim]: CNN(image) + Linear(proprio)."""

    def __init__(self, obs_dim: int, image_shape: tuple[int, int, int], out_dim: int) -> None:
        super().__init__()
        self.image_shape = tuple(int(x) for x in image_shape)
        image_size = math.prod(self.image_shape)
        self.proprio_dim = obs_dim - image_size
        if self.proprio_dim < 0:
            raise ValueError(f"observation of {obs_dim} numbers cannot hold an image of shape {self.image_shape}")
        layers: list[nn.Module] = []
        channels_in = self.image_shape[0]
        for channels, kernel, stride in zip(CNN_CHANNELS, CNN_KERNELS, CNN_STRIDES, strict=True):
            layers += [nn.Conv2d(channels_in, channels, kernel, stride), nn.ReLU()]
            channels_in = channels
        self.cnn = nn.Sequential(*layers, nn.Flatten())
        with torch.no_grad():
            flat = self.cnn(torch.zeros(1, *self.image_shape)).shape[1]
        self.image_proj = nn.Linear(flat, out_dim)
        self.proprio_proj = nn.Linear(self.proprio_dim, out_dim) if self.proprio_dim else None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        lead = obs.shape[:-1]
        images = obs[..., self.proprio_dim :].reshape(-1, *self.image_shape)
        features = self.image_proj(self.cnn(images)).reshape(*lead, -1)
        if self.proprio_proj is not None:
            features = features + self.proprio_proj(obs[..., : self.proprio_dim])
        return features


def make_obs_encoder(obs_dim: int, image_shape: tuple[int, int, int] | None, out_dim: int) -> nn.Module:
    """nn.Linear for vector observations, ImageObsEncoder when the task has an image."""
    if image_shape is None:
        return nn.Linear(obs_dim, out_dim)
    return ImageObsEncoder(obs_dim, image_shape, out_dim)


def image_size(image_shape: tuple[int, int, int] | None) -> int:
    """Numbers at the end of the flat observation that are image pixels (0 without an image)."""
    return 0 if image_shape is None else math.prod(image_shape)
