"""Train SynthER's diffusion model on real transitions and generate synthetic ones.

One `TransitionDiffusion` is one retrain: a freshly initialised residual-MLP denoiser (EDM
preconditioning, loss and sampler from edm.py), AdamW with a cosine learning-rate schedule,
gradient clipping at 1.0 and an EMA of the weights (ema-pytorch); samples come from the EMA
weights. Imports torch, numpy and ema-pytorch only (no learner).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from ema_pytorch import EMA

from methods.synther.denoiser import ResidualMLPDenoiser
from methods.synther.edm import EDMConfig, heun_sample, training_loss
from methods.synther.normalizer import TransitionNormalizer, Transitions, to_valid_transitions


@dataclass(frozen=True)
class DiffusionSettings:
    width: int = 1024
    blocks: int = 6
    train_steps: int = 100_000
    batch_size: int = 256
    learning_rate: float = 3e-4
    weight_decay: float = 0.0
    grad_clip: float = 1.0
    ema_beta: float = 0.995
    ema_update_every: int = 10
    sample_steps: int = 128
    sample_batch: int = 10_000

    @classmethod
    def from_config(cls, cfg: dict[str, Any]) -> DiffusionSettings:
        return cls(
            width=int(cfg["diffusion_width"]),
            blocks=int(cfg["diffusion_blocks"]),
            train_steps=int(cfg["diffusion_steps"]),
            batch_size=int(cfg["diffusion_batch_size"]),
            learning_rate=float(cfg["diffusion_learning_rate"]),
            weight_decay=float(cfg["diffusion_weight_decay"]),
            ema_beta=float(cfg["ema_beta"]),
            ema_update_every=int(cfg["ema_update_every"]),
            sample_steps=int(cfg["sample_steps"]),
            sample_batch=int(cfg["sample_batch"]),
        )


class TransitionDiffusion:
    def __init__(self, dim: int, settings: DiffusionSettings, device: str = "cpu", edm: EDMConfig | None = None) -> None:
        self.settings, self.device, self.edm = settings, device, edm or EDMConfig()
        self.net = ResidualMLPDenoiser(dim, settings.width, settings.blocks).to(device)
        self.ema = EMA(self.net, beta=settings.ema_beta, update_after_step=0, update_every=settings.ema_update_every)
        self.normalizer: TransitionNormalizer | None = None
        self.final_loss = float("nan")

    def fit(self, x: np.ndarray) -> float:
        """Train on raw flat vectors x [N, dim] (normalised here); returns the seconds it took."""
        started = time.monotonic()
        s = self.settings
        self.normalizer = TransitionNormalizer.fit(x)
        data = torch.as_tensor(self.normalizer.normalize(x), device=self.device)
        optimizer = torch.optim.AdamW(self.net.parameters(), lr=s.learning_rate, weight_decay=s.weight_decay)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=max(1, s.train_steps))
        losses: list[float] = []
        self.net.train()
        for step in range(s.train_steps):
            batch = data[torch.randint(0, len(data), (min(s.batch_size, len(data)),), device=self.device)]
            loss = training_loss(self.net, batch, self.edm)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.net.parameters(), s.grad_clip)
            optimizer.step()
            schedule.step()
            self.ema.update()
            if step >= s.train_steps - 100:
                losses.append(float(loss.detach()))
        self.final_loss = float(np.mean(losses)) if losses else float("nan")
        return time.monotonic() - started

    def sample_flat(self, n: int) -> np.ndarray:
        """n raw (denormalised) flat vectors from the EMA weights."""
        if self.normalizer is None:
            raise RuntimeError("sample before fit")
        net = self.ema.ema_model
        net.eval()
        chunks = []
        for start in range(0, n, self.settings.sample_batch):
            rows = min(self.settings.sample_batch, n - start)
            z = heun_sample(net, (rows, self.net.out.out_features), self.settings.sample_steps, self.edm, self.device)
            chunks.append(z.cpu().numpy())
        return self.normalizer.denormalize(np.concatenate(chunks, axis=0))

    def sample(self, n: int, obs_dim: int, act_dim: int) -> Transitions:
        return to_valid_transitions(self.sample_flat(n), obs_dim, act_dim)

    def state_dict(self) -> dict[str, Any]:
        norm = self.normalizer
        return {"net": self.net.state_dict(), "ema": self.ema.state_dict(), "mean": None if norm is None else norm.mean, "std": None if norm is None else norm.std, "final_loss": self.final_loss}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.net.load_state_dict(state["net"])
        self.ema.load_state_dict(state["ema"])
        self.normalizer = None if state["mean"] is None else TransitionNormalizer(state["mean"], state["std"])
        self.final_loss = state["final_loss"]
