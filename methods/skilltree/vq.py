"""Vector quantisation of skill embeddings: nearest code, straight-through gradient, VQ-VAE losses."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F


@dataclass
class Quantised:
    z_q: torch.Tensor  # [B, D] the chosen codes, with the straight-through gradient to z_e
    codes: torch.Tensor  # [B] int64, index of the nearest code
    codebook_loss: torch.Tensor  # ||sg(z_e) - e||^2: moves the codes
    commitment_loss: torch.Tensor  # ||z_e - sg(e)||^2: keeps the encoder near its code
    perplexity: torch.Tensor  # exp(entropy of the batch's code usage): 1 = one code, K = all evenly


class VectorQuantizer(nn.Module):
    def __init__(self, n_codes: int, dim: int) -> None:
        super().__init__()
        self.codebook = nn.Parameter(torch.randn(n_codes, dim) / dim**0.5)

    def nearest(self, z_e: torch.Tensor) -> torch.Tensor:
        return torch.cdist(z_e, self.codebook).argmin(dim=1)

    @torch.no_grad()
    def init_from(self, z_e: torch.Tensor, generator: torch.Generator) -> None:
        """Codes set to distinct encoder outputs (against codebook collapse at the start)."""
        pick = torch.randperm(len(z_e), generator=generator)[: len(self.codebook)]
        self.codebook[: len(pick)] = z_e[pick]

    def forward(self, z_e: torch.Tensor) -> Quantised:
        codes = self.nearest(z_e)
        e = self.codebook[codes]
        z_q = z_e + (e - z_e).detach()  # straight-through: forward e, backward identity to z_e
        usage = torch.bincount(codes, minlength=len(self.codebook)).float() / len(codes)
        entropy = -(usage * torch.log(usage.clamp_min(1e-12))).sum()
        return Quantised(z_q, codes, F.mse_loss(e, z_e.detach()), F.mse_loss(z_e, e.detach()), torch.exp(entropy))
