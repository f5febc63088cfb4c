"""SynthER's denoiser network F(x, c_noise): a residual MLP conditioned on the noise level.

    h = Linear(x) + time_mlp(fourier(c_noise))       input projection plus time embedding
    h = h + Linear(act(Linear(norm(h))))              `blocks` times
    F = Linear(act(norm(h)))                          back to the input dimension

The time embedding is random Fourier features of the scalar c_noise (fixed random frequencies,
sin and cos), followed by a small MLP. Only torch is imported here.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class RandomFourierFeatures(nn.Module):
    def __init__(self, dim: int) -> None:
        super().__init__()
        if dim % 2:
            raise ValueError(f"Fourier feature dim must be even, got {dim}")
        self.register_buffer("freqs", torch.randn(dim // 2))

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        angles = t.reshape(-1, 1) * self.freqs[None] * 2.0 * math.pi
        return torch.cat([t.reshape(-1, 1), angles.sin(), angles.cos()], dim=1)


class ResidualBlock(nn.Module):
    def __init__(self, width: int, layer_norm: bool) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(width) if layer_norm else nn.Identity()
        self.linear_in = nn.Linear(width, width)
        self.linear_out = nn.Linear(width, width)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return h + self.linear_out(torch.relu(self.linear_in(self.norm(h))))


class ResidualMLPDenoiser(nn.Module):
    def __init__(self, dim: int, width: int, blocks: int, time_dim: int = 128, fourier_dim: int = 16, layer_norm: bool = True) -> None:
        super().__init__()
        self.fourier = RandomFourierFeatures(fourier_dim)
        self.time_mlp = nn.Sequential(nn.Linear(fourier_dim + 1, time_dim), nn.SiLU(), nn.Linear(time_dim, width))
        self.proj = nn.Linear(dim, width)
        self.blocks = nn.ModuleList(ResidualBlock(width, layer_norm) for _ in range(blocks))
        self.norm = nn.LayerNorm(width) if layer_norm else nn.Identity()
        self.out = nn.Linear(width, dim)

    def forward(self, x: torch.Tensor, c_noise: torch.Tensor) -> torch.Tensor:
        h = self.proj(x) + self.time_mlp(self.fourier(c_noise))
        for block in self.blocks:
            h = block(h)
        return self.out(torch.relu(self.norm(h)))
