"""A soft decision tree over observations: sigmoid routing at 2^d - 1 inner nodes, a categorical
distribution at each of the 2^d leaves; the output is the routing-weighted mixture of the leaves."""

from __future__ import annotations

import torch
from torch import nn


class SoftDecisionTree(nn.Module):
    def __init__(self, obs_dim: int, n_classes: int, depth: int) -> None:
        super().__init__()
        self.depth = depth
        self.inner = nn.Linear(obs_dim, 2**depth - 1)  # one routing hyperplane per inner node (breadth-first)
        self.leaf_logits = nn.Parameter(torch.zeros(2**depth, n_classes))

    def leaf_probs(self, obs: torch.Tensor) -> torch.Tensor:
        """[B, 2^d] probability of reaching each leaf (rows sum to 1)."""
        right = torch.sigmoid(self.inner(obs))
        mu = torch.ones(len(obs), 1, device=obs.device)
        for level in range(self.depth):
            d = right[:, 2**level - 1 : 2 ** (level + 1) - 1]
            mu = torch.stack((mu * (1 - d), mu * d), dim=-1).reshape(len(obs), 2 ** (level + 1))
        return mu

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """[B, K] log-probabilities of the classes."""
        mix = self.leaf_probs(obs) @ torch.softmax(self.leaf_logits, dim=-1)
        return torch.log(mix.clamp_min(1e-8))
