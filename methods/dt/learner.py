"""The DT learner shared by `dt`, `e2dt`, its ablations and `relo`: the weighted action-loss
update, the ODT entropy regulariser with a learnable temperature, and the model signals the
samplers use (latent embeddings z(w), MC-dropout action means, per-window losses).

Loss of a mini-batch B with sampler weights ω (Σ_i ω_i = 1, self-normalised in the batch):

    L_DT      = Σ_i ω_i Σ_{j<H, valid} ℓ(a_{t+j}; μ_θ, σ_θ | s_{t:t+j}, R̂_{t:t+j})    (the paper's L_DT)
    L_entropy = -T · Σ_i ω_i Σ_{j valid} Ĥ_ij                                       (ODT's entropy bonus)
    L_T       = T · (mean_valid Ĥ - target_entropy), gradient to log T only          (ODT's temperature loss)

ℓ is the per-step action loss of `action_loss` (methods/dt/action_loss.py): the paper's (and
ODT's) -log π_θ with a learned σ, the NLL with a fixed σ, β-NLL, or MSE on the mean. The NLL
columns of train.csv and the samplers' NLL signals are always the Gaussian NLL itself.
Ĥ_ij is the (closed-form) entropy of the policy's Gaussian at that step; T = exp(log T) is
detached in L_entropy; the target entropy is `target_entropy_per_dim · act_dim` (ODT: -act_dim).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from methods.dt.action_loss import log_std_range, step_loss
from methods.dt.model import DecisionTransformer, DTShape, gaussian_entropy, gaussian_log_prob
from methods.dt.replay import TorchWindows, WindowBatch, to_torch
from methods.obs_normalizer import ObsNormalizer


@dataclass
class UpdateStats:
    loss: float  # the objective: Σ_i ω_i Σ_j ℓ_ij - T·(weighted entropy)
    nll: float  # Σ_i ω_i NLL_i (per-window sums)
    nll_per_step: float  # unweighted mean NLL over the batch's valid steps
    entropy: float  # mean entropy estimate per valid step
    temperature: float
    window_nll: np.ndarray  # [B] per-window NLL sums (pre-update, with dropout), detached
    action_mse: float = float("nan")  # unweighted mean (a - clip(μ))² over the batch's valid steps and action dims


def shape_from_config(cfg: dict[str, Any], obs_dim: int, act_dim: int, horizon: int, image_shape: tuple[int, int, int] | None = None) -> DTShape:
    log_std_min, log_std_max = log_std_range(cfg)
    return DTShape(
        obs_dim=obs_dim,
        act_dim=act_dim,
        context=int(cfg["H"]),
        max_timestep=int(horizon) + 1,
        embed_dim=int(cfg["embed_dim"]),
        n_layers=int(cfg["n_layers"]),
        n_heads=int(cfg["n_heads"]),
        dropout=float(cfg["dropout"]),
        log_std_min=log_std_min,
        log_std_max=log_std_max,
        image_shape=image_shape,
    )


class DTLearner:
    def __init__(self, shape: DTShape, cfg: dict[str, Any], normalizer: ObsNormalizer, device: str) -> None:
        self.shape = shape
        self.device = device
        self.normalizer = normalizer
        self.rtg_scale = float(cfg["rtg_scale"])
        self.grad_clip = float(cfg["grad_clip"])
        self.embed_batch_size = int(cfg["embed_batch_size"])
        self.action_loss = str(cfg["action_loss"])
        self.beta_nll_exponent = float(cfg["beta_nll_exponent"])
        self.model = DecisionTransformer(shape).to(device)
        self.optimizer = torch.optim.AdamW(self.model.parameters(), lr=float(cfg["lr"]), weight_decay=float(cfg["weight_decay"]))
        warmup = max(int(cfg["warmup_steps"]), 1)
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(self.optimizer, lambda step: min((step + 1) / warmup, 1.0))
        self.log_temperature = torch.tensor(float(np.log(float(cfg["init_temperature"]))), device=device, requires_grad=True)
        self.temperature_optimizer = torch.optim.Adam([self.log_temperature], lr=float(cfg["temperature_lr"]), betas=(0.9, 0.999))
        self.target_entropy = float(cfg["target_entropy_per_dim"]) * shape.act_dim
        self.updates = 0

    # inputs
    def inputs(self, batch: WindowBatch) -> TorchWindows:
        return to_torch(batch, self.normalizer.mean, self.normalizer.std, self.rtg_scale, self.device)

    @property
    def temperature(self) -> float:
        return float(self.log_temperature.detach().exp())

    # losses
    def window_nll(self, x: TorchWindows, model: DecisionTransformer | None = None) -> torch.Tensor:
        """[B] per-window NLL Σ_j -log π(a_j | ...) over valid steps, in the model's current mode."""
        out = (model or self.model)(x.rtg, x.states, x.actions, x.timesteps)
        logp = gaussian_log_prob(x.actions, out.mu, out.log_std)
        return -(logp * x.mask).sum(1)

    def set_learning_rate(self, lr: float) -> None:
        """Set the optimiser's learning rate for the next update (the online phase's own schedule,
        methods/dt/training.py); call `update(..., step_scheduler=False)` then, so the pretraining
        schedule does not overwrite it."""
        for group in self.optimizer.param_groups:
            group["lr"] = float(lr)

    def update(self, x: TorchWindows, weights: np.ndarray, step_scheduler: bool = True) -> UpdateStats:
        """One gradient step on the ω-weighted DT loss (weights are renormalised to sum to 1)."""
        w = torch.as_tensor(np.asarray(weights, dtype=np.float64) / float(np.sum(weights)), dtype=torch.float32, device=self.device)
        self.model.train()
        out = self.model(x.rtg, x.states, x.actions, x.timesteps)
        mask = x.mask.float()
        loss_steps = step_loss(self.action_loss, x.actions, out.mu, out.log_std, self.beta_nll_exponent) * mask
        nll_steps = -gaussian_log_prob(x.actions, out.mu, out.log_std).detach() * mask
        ent_steps = gaussian_entropy(out.log_std) * mask
        window_nll = nll_steps.sum(1)
        nll = (w * window_nll).sum()
        entropy_weighted = (w * ent_steps.sum(1)).sum()
        temperature = self.log_temperature.detach().exp()
        loss = (w * loss_steps.sum(1)).sum() - temperature * entropy_weighted
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.grad_clip)
        self.optimizer.step()
        if step_scheduler:
            self.scheduler.step()
        valid = mask.sum().clamp(min=1.0)
        squared_error = ((x.actions - out.mu.detach().clamp(-1.0, 1.0)) ** 2).mean(-1) * mask
        entropy_mean = ent_steps.sum().detach() / valid
        temperature_loss = self.log_temperature.exp() * (entropy_mean - self.target_entropy)
        self.temperature_optimizer.zero_grad(set_to_none=True)
        temperature_loss.backward()
        self.temperature_optimizer.step()
        self.updates += 1
        return UpdateStats(
            loss=float(loss.detach()),
            nll=float(nll.detach()),
            nll_per_step=float(nll_steps.sum().detach() / valid),
            entropy=float(entropy_mean),
            temperature=self.temperature,
            window_nll=window_nll.detach().cpu().numpy(),
            action_mse=float(squared_error.sum() / valid),
        )

    # signals for the samplers (chunked over the pool)
    @torch.no_grad()
    def embed(self, batch: WindowBatch) -> np.ndarray:
        """z(w) [N, d]: the mean of the final hidden states of the window's valid state tokens,
        with the model in eval mode (no dropout)."""
        self.model.eval()
        chunks = []
        for lo in range(0, len(batch), self.embed_batch_size):
            x = self.inputs(batch.subset(np.arange(lo, min(lo + self.embed_batch_size, len(batch)))))
            h = self.model(x.rtg, x.states, x.actions, x.timesteps).hidden
            m = x.mask.float()[..., None]
            chunks.append(((h * m).sum(1) / m.sum(1).clamp(min=1.0)).cpu().numpy())
        return np.concatenate(chunks).astype(np.float64)

    @torch.no_grad()
    def mc_action_means(self, batch: WindowBatch, passes: int) -> np.ndarray:
        """[M, N, H, act] predicted actions clip(μ, -1, 1) of M stochastic passes with dropout on
        (train mode); 0 on padded steps."""
        self.model.train()
        out = np.zeros((passes, len(batch), self.shape.context, self.shape.act_dim))
        for lo in range(0, len(batch), self.embed_batch_size):
            hi = min(lo + self.embed_batch_size, len(batch))
            x = self.inputs(batch.subset(np.arange(lo, hi)))
            m = x.mask.float()[..., None]
            for p in range(passes):
                mu = self.model(x.rtg, x.states, x.actions, x.timesteps).mu
                out[p, lo:hi, : mu.shape[1]] = (mu.clamp(-1.0, 1.0) * m).cpu().numpy()
        self.model.eval()
        return out

    @torch.no_grad()
    def action_squared_error(self, batch: WindowBatch, step_mask: np.ndarray) -> float:
        """Teacher-forced mean (a - clip(μ))² over the steps of `step_mask` [N, H] (and action
        dims), the model in eval mode: the held-out diagnostic of train.csv."""
        was_training = self.model.training
        self.model.eval()
        total, count = 0.0, 0.0
        for lo in range(0, len(batch), self.embed_batch_size):
            rows = np.arange(lo, min(lo + self.embed_batch_size, len(batch)))
            x = self.inputs(batch.subset(rows))
            mu = self.model(x.rtg, x.states, x.actions, x.timesteps).mu.clamp(-1.0, 1.0)
            m = torch.as_tensor(step_mask[rows], dtype=torch.float32, device=self.device)
            total += float((((x.actions - mu) ** 2).mean(-1) * m).sum())
            count += float(m.sum())
        self.model.train(was_training)
        return total / count if count else float("nan")

    @torch.no_grad()
    def eval_window_nll(self, batch: WindowBatch, model: DecisionTransformer | None = None) -> np.ndarray:
        """[N] per-window NLL with `model` (default: the online DT) in eval mode."""
        net = model or self.model
        was_training = net.training
        net.eval()
        chunks = []
        for lo in range(0, len(batch), self.embed_batch_size):
            x = self.inputs(batch.subset(np.arange(lo, min(lo + self.embed_batch_size, len(batch)))))
            chunks.append(self.window_nll(x, net).cpu().numpy().astype(np.float64))
        net.train(was_training)
        return np.concatenate(chunks)

    def copy_model(self) -> DecisionTransformer:
        twin = copy.deepcopy(self.model)
        for p in twin.parameters():
            p.requires_grad_(False)
        return twin.eval()

    # checkpoints
    def state_dict(self) -> dict[str, Any]:
        return {
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "log_temperature": self.log_temperature.detach().cpu(),
            "temperature_optimizer": self.temperature_optimizer.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        with torch.no_grad():
            self.log_temperature.copy_(state["log_temperature"].to(self.device))
        self.temperature_optimizer.load_state_dict(state["temperature_optimizer"])
        self.updates = int(state["updates"])
