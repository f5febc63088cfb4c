"""MAPLE's hybrid SAC (Nasiriany et al. 2022, Sec. IV), in one place.

The action is a primitive k (one of K) and a shared parameter vector x in [-1, 1]^P, of which
primitive k reads its first d_k entries (`masks[k]`). The policy factorises as
pi(k, x | s) = pi_task(k | s) * pi_param(x | s, k): a categorical task head and one tanh-Gaussian
parameter head per primitive. Two critics Q(s, onehot(k), x * masks[k]) with Polyak targets.

Because K is small the expectation over k is exact: every loss samples x for every primitive
and weighs by pi_task(k | s) instead of sampling k.

    V(s')       = sum_k pi(k|s') [ min_j Q'_j(s', k, x'_k) - a_task log pi(k|s') - a_param log pi(x'_k|s',k) ]
    critic loss = sum_j (Q_j(s, k, x) - (r + d (1 - terminal) V(s')))^2      d: gamma, or the
                  transition's own discount (gamma^n over its n low-level steps, `smdp` rewards)
    actor loss  = sum_k pi(k|s) [ a_task log pi(k|s) + a_param log pi(x_k|s,k) - min_j Q_j(s, k, x_k) ]
    temperature losses: log a_task * (H_task - 0.5 log K),
                        log a_param * sum_k pi(k|s) (-log pi(x_k|s,k) - (-d_k))     (both detached)

so a temperature rises while its entropy is below its target. Parameters a primitive does not
read are masked out of the critic's input and out of log pi(x | s, k).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(inputs: int, hidden: list[int], outputs: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(inputs, width), nn.ReLU()]
        inputs = width
    layers.append(nn.Linear(inputs, outputs))
    return nn.Sequential(*layers)


class HybridActor(nn.Module):
    """pi_task(k | s) (logits) and pi_param(x | s, k) for every k (tanh-Gaussian)."""

    def __init__(self, obs_dim: int, masks: torch.Tensor, hidden: list[int]) -> None:
        super().__init__()
        self.k, self.p = masks.shape
        self.register_buffer("masks", masks.clone())
        self.task = mlp(obs_dim, hidden, self.k)
        self.param = mlp(obs_dim, hidden, 2 * self.k * self.p)

    def heads(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        logits = self.task(obs)
        mean, log_std = self.param(obs).view(-1, self.k, self.p, 2).unbind(-1)
        return logits, mean, torch.clamp(log_std, LOG_STD_MIN, LOG_STD_MAX)

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """For every primitive: probs [B, K], log pi(k|s) [B, K], x_k [B, K, P] (masked),
        log pi(x_k | s, k) [B, K]."""
        logits, mean, log_std = self.heads(obs)
        log_pk = F.log_softmax(logits, dim=-1)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        x = torch.tanh(u)
        log_px = -0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi) - torch.log(1 - x.pow(2) + 1e-6)
        log_px = (log_px * self.masks).sum(-1)
        return log_pk.exp(), log_pk, x * self.masks, log_px

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool) -> tuple[int, np.ndarray]:
        logits, mean, log_std = self.heads(obs[None])
        if deterministic:
            k = int(torch.argmax(logits[0]))
            x = torch.tanh(mean[0, k])
        else:
            k = int(torch.distributions.Categorical(logits=logits[0]).sample())
            x = torch.tanh(mean[0, k] + log_std[0, k].exp() * torch.randn_like(mean[0, k]))
        return k, (x * self.masks[k]).cpu().numpy()


class HybridCritic(nn.Module):
    """Two Q(s, onehot(k), x) networks."""

    def __init__(self, obs_dim: int, k: int, p: int, hidden: list[int]) -> None:
        super().__init__()
        self.k = k
        self.q = nn.ModuleList([mlp(obs_dim + k + p, hidden, 1) for _ in range(2)])

    def forward(self, obs: torch.Tensor, onehot: torch.Tensor, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        inputs = torch.cat([obs, onehot, x], dim=-1)
        return self.q[0](inputs).squeeze(-1), self.q[1](inputs).squeeze(-1)

    def every_primitive(self, obs: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """min_j Q_j(s, k, x_k) for every k: obs [B, D], x [B, K, P] -> [B, K]."""
        b = obs.shape[0]
        onehot = torch.eye(self.k, device=obs.device).expand(b, self.k, self.k)
        q1, q2 = self(obs[:, None].expand(b, self.k, obs.shape[1]), onehot, x)
        return torch.min(q1, q2)


@dataclass
class Batch:
    obs: torch.Tensor
    primitive: torch.Tensor  # int64 [B]
    params: torch.Tensor  # [B, P], already masked
    reward: torch.Tensor
    next_obs: torch.Tensor
    terminal: torch.Tensor
    discount: torch.Tensor | None = None  # per transition; None: gamma for every one


class HybridSAC:
    def __init__(self, obs_dim: int, masks: np.ndarray, cfg: dict[str, Any], device: str = "cpu") -> None:
        self.device = device
        hidden = [int(n) for n in cfg["hidden"]]
        masks_t = torch.as_tensor(masks, dtype=torch.float32)
        self.k, self.p = masks_t.shape
        self.actor = HybridActor(obs_dim, masks_t, hidden).to(device)
        self.critic = HybridCritic(obs_dim, self.k, self.p, hidden).to(device)
        self.critic_target = HybridCritic(obs_dim, self.k, self.p, hidden).to(device)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.log_alpha_task = torch.tensor(math.log(float(cfg["init_alpha"])), device=device, requires_grad=True)
        self.log_alpha_param = torch.tensor(math.log(float(cfg["init_alpha"])), device=device, requires_grad=True)
        self.target_task_entropy = float(cfg["task_entropy_scale"]) * math.log(self.k)
        self.target_param_entropy = -masks_t.sum(-1).to(device)  # -d_k per primitive
        lr = float(cfg["learning_rate"])
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha_task, self.log_alpha_param], lr=lr)
        self.gamma, self.tau = float(cfg["gamma"]), float(cfg["tau"])
        self.updates = 0

    @torch.no_grad()
    def td_target(self, batch: Batch, alpha_task: torch.Tensor, alpha_param: torch.Tensor) -> torch.Tensor:
        """r + d (1 - terminal) V(s'), d the transition's discount (gamma when the batch has none)."""
        probs, log_pk, x, log_px = self.actor.sample(batch.next_obs)
        q_next = self.critic_target.every_primitive(batch.next_obs, x)
        v_next = (probs * (q_next - alpha_task * log_pk - alpha_param * log_px)).sum(-1)
        discount = self.gamma if batch.discount is None else batch.discount
        return batch.reward + discount * (1.0 - batch.terminal) * v_next

    def update(self, batch: Batch) -> dict[str, float]:
        alpha_task, alpha_param = self.log_alpha_task.exp().detach(), self.log_alpha_param.exp().detach()
        target = self.td_target(batch, alpha_task, alpha_param)
        onehot = F.one_hot(batch.primitive, self.k).float()
        q1, q2 = self.critic(batch.obs, onehot, batch.params)
        critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.critic_opt.step()

        probs, log_pk, x, log_px = self.actor.sample(batch.obs)
        q_pi = self.critic.every_primitive(batch.obs, x)
        actor_loss = (probs * (alpha_task * log_pk + alpha_param * log_px - q_pi)).sum(-1).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()

        task_entropy = -(probs * log_pk).sum(-1).detach()
        param_gap = (probs * (-log_px - self.target_param_entropy)).sum(-1).detach()
        alpha_loss = (self.log_alpha_task * (task_entropy - self.target_task_entropy)).mean() + (self.log_alpha_param * param_gap).mean()
        self.alpha_opt.zero_grad()
        alpha_loss.backward()
        self.alpha_opt.step()

        with torch.no_grad():
            for p, tp in zip(self.critic.parameters(), self.critic_target.parameters(), strict=True):
                tp.mul_(1.0 - self.tau).add_(self.tau * p)
        self.updates += 1
        return {
            "critic_loss": float(critic_loss.detach()),
            "actor_loss": float(actor_loss.detach()),
            "alpha_task": float(alpha_task),
            "alpha_param": float(alpha_param),
            "task_entropy": float(task_entropy.mean()),
        }

    def state_dict(self) -> dict[str, Any]:
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": [float(self.log_alpha_task.detach()), float(self.log_alpha_param.detach())],
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "alpha_opt": self.alpha_opt.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha_task.fill_(state["log_alpha"][0])
            self.log_alpha_param.fill_(state["log_alpha"][1])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.alpha_opt.load_state_dict(state["alpha_opt"])
        self.updates = int(state["updates"])
