"""SAC for a discrete action space (the skill index) with the entropy term replaced by a KL to a
fixed prior (SPiRL): the policy maximises Q - alpha * KL(pi || p), alpha is tuned so the KL stays
near a target divergence. One transition is one skill: s, k, the summed reward of its h steps, s'."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F


@dataclass
class Batch:
    obs: torch.Tensor  # [B, obs_dim]
    skill: torch.Tensor  # [B] int64
    reward: torch.Tensor  # [B]
    next_obs: torch.Tensor  # [B, obs_dim]
    done: torch.Tensor  # [B] 1.0 where the episode terminated (not truncated) within the skill


def kl_to_prior(log_pi: torch.Tensor, log_prior: torch.Tensor) -> torch.Tensor:
    """[B] KL(pi || p) of categorical distributions given as log-probabilities [B, K]."""
    return (log_pi.exp() * (log_pi - log_prior)).sum(dim=-1)


def critic_loss(q1: torch.Tensor, q2: torch.Tensor, batch: Batch, next_log_pi: torch.Tensor, next_log_prior: torch.Tensor, next_q_target: torch.Tensor, alpha: float, gamma: float) -> torch.Tensor:
    """q1, q2: [B, K] online critics at obs; next_q_target: [B, K] min of the target critics at next_obs.
    Target: r + gamma (1 - done) (E_{k'~pi} Q'(s', k') - alpha KL(pi(s') || p(s')))."""
    with torch.no_grad():
        v_next = (next_log_pi.exp() * next_q_target).sum(dim=-1) - alpha * kl_to_prior(next_log_pi, next_log_prior)
        target = batch.reward + gamma * (1.0 - batch.done) * v_next
    k = batch.skill[:, None]
    return F.mse_loss(q1.gather(1, k)[:, 0], target) + F.mse_loss(q2.gather(1, k)[:, 0], target)


def actor_loss(log_pi: torch.Tensor, log_prior: torch.Tensor, q_min: torch.Tensor, alpha: float) -> torch.Tensor:
    """E_s [alpha KL(pi || p) - E_{k~pi} Q(s, k)], exact over the K skills; q_min is detached."""
    return (alpha * kl_to_prior(log_pi, log_prior) - (log_pi.exp() * q_min.detach()).sum(dim=-1)).mean()


def alpha_loss(log_alpha: torch.Tensor, kl: torch.Tensor, target_kl: float) -> torch.Tensor:
    """Raises alpha when the policy's KL to the prior exceeds the target, lowers it otherwise."""
    return (log_alpha * (target_kl - kl.detach())).mean()
