"""EDM (Karras et al. 2022, "Elucidating the Design Space of Diffusion-Based Generative Models"),
the parts SynthER uses: the noise levels, the preconditioning of a raw network F into the
denoiser D, the training loss and the stochastic Heun sampler (EDM's Algorithm 2).

    D(x; σ) = c_skip(σ) x + c_out(σ) F(c_in(σ) x, c_noise(σ))
    c_skip = σ_d² / (σ² + σ_d²)     c_out = σ σ_d / sqrt(σ² + σ_d²)
    c_in   = 1 / sqrt(σ² + σ_d²)     c_noise = log(σ) / 4
    loss   = E_{log σ ~ N(P_mean, P_std²)} λ(σ) ||D(x + σ n; σ) - x||²,  λ = (σ² + σ_d²) / (σ σ_d)²

Only torch is imported here; `net(x, c_noise)` is any module of that signature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn


@dataclass(frozen=True)
class EDMConfig:
    sigma_min: float = 0.002
    sigma_max: float = 80.0
    sigma_data: float = 1.0
    rho: float = 7.0
    p_mean: float = -1.2
    p_std: float = 1.2
    s_churn: float = 80.0  # SynthER's sampler settings (its elucidated_diffusion defaults)
    s_tmin: float = 0.05
    s_tmax: float = 50.0
    s_noise: float = 1.003


def denoise(net: nn.Module, x: torch.Tensor, sigma: torch.Tensor, cfg: EDMConfig) -> torch.Tensor:
    """D(x; σ) for a batch x [B, d] and noise levels σ [B] (or a scalar tensor)."""
    sigma = sigma.reshape(-1, 1).expand(x.shape[0], 1).to(x)
    sd2 = cfg.sigma_data**2
    c_skip = sd2 / (sigma**2 + sd2)
    c_out = sigma * cfg.sigma_data / (sigma**2 + sd2).sqrt()
    c_in = 1.0 / (sigma**2 + sd2).sqrt()
    c_noise = sigma.log().squeeze(1) / 4.0
    return c_skip * x + c_out * net(c_in * x, c_noise)


def training_loss(net: nn.Module, x: torch.Tensor, cfg: EDMConfig) -> torch.Tensor:
    """EDM's weighted denoising loss on a clean batch x [B, d], averaged over batch and dims."""
    sigma = (cfg.p_mean + cfg.p_std * torch.randn(x.shape[0], device=x.device)).exp()
    noisy = x + sigma[:, None] * torch.randn_like(x)
    weight = (sigma**2 + cfg.sigma_data**2) / (sigma * cfg.sigma_data) ** 2
    return (weight[:, None] * (denoise(net, noisy, sigma, cfg) - x) ** 2).mean()


def noise_levels(steps: int, cfg: EDMConfig) -> torch.Tensor:
    """σ_0 > ... > σ_{N-1} = σ_min (EDM eq. 5), then σ_N = 0: steps + 1 values."""
    i = torch.arange(steps, dtype=torch.float64)
    inv = 1.0 / cfg.rho
    last = max(steps - 1, 1)
    sigmas = (cfg.sigma_max**inv + i / last * (cfg.sigma_min**inv - cfg.sigma_max**inv)) ** cfg.rho
    return torch.cat([sigmas, torch.zeros(1, dtype=torch.float64)]).float()


@torch.no_grad()
def heun_sample(net: nn.Module, shape: tuple[int, int], steps: int, cfg: EDMConfig, device: str | torch.device = "cpu", generator: torch.Generator | None = None) -> torch.Tensor:
    """EDM's stochastic Heun sampler: `shape[0]` samples of dimension `shape[1]` in `steps` steps."""
    sigmas = noise_levels(steps, cfg).to(device)
    gamma_max = min(cfg.s_churn / steps, math.sqrt(2.0) - 1.0)
    x = torch.randn(shape, device=device, generator=generator) * sigmas[0]
    for i in range(steps):
        sigma, sigma_next = float(sigmas[i]), float(sigmas[i + 1])
        gamma = gamma_max if cfg.s_tmin <= sigma <= cfg.s_tmax else 0.0
        sigma_hat = sigma * (1.0 + gamma)
        if gamma > 0:
            eps = torch.randn(shape, device=device, generator=generator) * cfg.s_noise
            x = x + math.sqrt(sigma_hat**2 - sigma**2) * eps
        d = (x - denoise(net, x, torch.tensor(sigma_hat, device=device), cfg)) / sigma_hat
        x_next = x + (sigma_next - sigma_hat) * d
        if sigma_next > 0:  # second-order correction (skipped on the last step to σ = 0)
            d_next = (x_next - denoise(net, x_next, torch.tensor(sigma_next, device=device), cfg)) / sigma_next
            x_next = x + (sigma_next - sigma_hat) * 0.5 * (d + d_next)
        x = x_next
    return x
