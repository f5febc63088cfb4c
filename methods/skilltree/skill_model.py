"""The offline skill model: a GRU encoder of an h-step segment -> z_e -> VQ code z_q; a closed-loop
decoder pi_l(a | s_t, z_q); a soft-decision-tree skill prior p(k | s_0) fit to the segment's code."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

from methods.skilltree.soft_tree import SoftDecisionTree
from methods.skilltree.vq import VectorQuantizer


def mlp(inp: int, out: int, hidden: int, layers: int) -> nn.Sequential:
    dims = [inp] + [hidden] * layers
    blocks: list[nn.Module] = []
    for a, b in zip(dims[:-1], dims[1:], strict=True):
        blocks += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*blocks, nn.Linear(dims[-1], out))


@dataclass
class SkillLosses:
    total: torch.Tensor
    reconstruction: torch.Tensor
    codebook: torch.Tensor
    commitment: torch.Tensor
    prior_nll: torch.Tensor
    perplexity: torch.Tensor


class SkillModel(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int, n_skills: int, code_dim: int, hidden: int, layers: int, prior_depth: int) -> None:
        super().__init__()
        self.encoder = nn.GRU(obs_dim + act_dim, hidden, batch_first=True)
        self.to_code = nn.Linear(hidden, code_dim)
        self.vq = VectorQuantizer(n_skills, code_dim)
        self.decoder = mlp(obs_dim + code_dim, act_dim, hidden, layers)
        self.prior = SoftDecisionTree(obs_dim, n_skills, prior_depth)

    def encode(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """z_e [B, D] of segments obs [B, h, obs_dim], act [B, h, act_dim] (normalised obs)."""
        _, last = self.encoder(torch.cat((obs, act), dim=-1))
        return self.to_code(last[0])

    def decode(self, obs: torch.Tensor, z_q: torch.Tensor) -> torch.Tensor:
        """Actions in [-1, 1] for observations [..., obs_dim] under skill codes [..., D]."""
        return torch.tanh(self.decoder(torch.cat((obs, z_q), dim=-1)))

    def skill_action(self, obs: torch.Tensor, skills: torch.Tensor) -> torch.Tensor:
        return self.decode(obs, self.vq.codebook[skills])

    def losses(self, obs: torch.Tensor, act: torch.Tensor, commitment: float) -> SkillLosses:
        q = self.vq(self.encode(obs, act))
        z = q.z_q[:, None].expand(-1, obs.shape[1], -1)
        reconstruction = F.mse_loss(self.decode(obs, z), act)
        prior_nll = F.nll_loss(self.prior(obs[:, 0]), q.codes)  # the code is a fixed target: no gradient to the encoder
        total = reconstruction + q.codebook_loss + commitment * q.commitment_loss + prior_nll
        return SkillLosses(total, reconstruction, q.codebook_loss, q.commitment_loss, prior_nll, q.perplexity)
