"""The Decision Transformer of the E²DT learner, in the style of Online DT (Zheng et al. 2022).

Per time step t three tokens, in this order: return-to-go R̂_t, state s_t, action a_t. Each
gets its own linear embedding (for image observations the state's is a small CNN,
methods/obs_encoder.py) plus a learned embedding of the absolute time step t, then a
LayerNorm; a causal GPT-style transformer (pre-norm blocks, dropout in attention, MLP and
embeddings) runs over the 3L tokens of an L-step window. The action a_t is predicted from the
final hidden state of the *state* token s_t, which attends to R̂_≤t, s_≤t and a_<t only.

Action head: a diagonal Gaussian on the action itself, a ~ N(μ(h), σ(h)²), with μ linear in the
hidden state and a state-dependent learned log σ squashed into [log_std_min, log_std_max] (as
ODT); actions leave the policy clipped to the Box [-1, 1]. The deterministic action is clip(μ).
(We tried ODT's tanh-squashed Gaussian first: on scripted-expert logs, where many actions sit
exactly on ±1, its NLL is maximised by inflating σ — the change-of-variables term rewards
saturated actions with free nats — and μ barely learns; see methods/README.md.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn

from methods.obs_encoder import make_obs_encoder


@dataclass(frozen=True)
class DTShape:
    obs_dim: int
    act_dim: int
    context: int  # H, the window length
    max_timestep: int  # time steps >= this share the last time embedding
    embed_dim: int = 128
    n_layers: int = 3
    n_heads: int = 1
    dropout: float = 0.1
    log_std_min: float = -5.0
    log_std_max: float = 2.0
    image_shape: tuple[int, int, int] | None = None  # image observations: a CNN embeds the state token


class CausalSelfAttention(nn.Module):
    def __init__(self, dim: int, heads: int, dropout: float) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"embed_dim {dim} must be divisible by n_heads {heads}")
        self.heads = heads
        self.qkv = nn.Linear(dim, 3 * dim)
        self.proj = nn.Linear(dim, dim)
        self.attn_drop = nn.Dropout(dropout)
        self.resid_drop = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        b, n, d = x.shape
        q, k, v = self.qkv(x).view(b, n, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        att = (q @ k.transpose(-2, -1)) / math.sqrt(d // self.heads)
        att = att.masked_fill(~mask[:n, :n], float("-inf"))
        att = self.attn_drop(torch.softmax(att, dim=-1))
        y = (att @ v).transpose(1, 2).reshape(b, n, d)
        return self.resid_drop(self.proj(y))


class Block(nn.Module):
    def __init__(self, dim: int, heads: int, dropout: float) -> None:
        super().__init__()
        self.ln1 = nn.LayerNorm(dim)
        self.attn = CausalSelfAttention(dim, heads, dropout)
        self.ln2 = nn.LayerNorm(dim)
        self.mlp = nn.Sequential(nn.Linear(dim, 4 * dim), nn.GELU(), nn.Linear(4 * dim, dim), nn.Dropout(dropout))

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        x = x + self.attn(self.ln1(x), mask)
        return x + self.mlp(self.ln2(x))


@dataclass
class DTOutput:
    hidden: torch.Tensor  # [B, L, d] final hidden state of each state token
    mu: torch.Tensor  # [B, L, act] action mean (unclipped)
    log_std: torch.Tensor  # [B, L, act]


class DecisionTransformer(nn.Module):
    def __init__(self, shape: DTShape) -> None:
        super().__init__()
        self.shape = shape
        d = shape.embed_dim
        self.embed_rtg = nn.Linear(1, d)
        self.embed_state = make_obs_encoder(shape.obs_dim, shape.image_shape, d)
        self.embed_action = nn.Linear(shape.act_dim, d)
        self.embed_timestep = nn.Embedding(shape.max_timestep, d)
        self.embed_ln = nn.LayerNorm(d)
        self.drop = nn.Dropout(shape.dropout)
        self.blocks = nn.ModuleList(Block(d, shape.n_heads, shape.dropout) for _ in range(shape.n_layers))
        self.ln_f = nn.LayerNorm(d)
        self.mu_head = nn.Linear(d, shape.act_dim)
        self.log_std_head = nn.Linear(d, shape.act_dim)
        n = 3 * shape.context
        self.register_buffer("causal_mask", torch.tril(torch.ones(n, n, dtype=torch.bool)), persistent=False)
        self.apply(self._init)

    @staticmethod
    def _init(module: nn.Module) -> None:
        if isinstance(module, nn.Linear):
            nn.init.normal_(module.weight, std=0.02)
            nn.init.zeros_(module.bias)
        elif isinstance(module, nn.Embedding):
            nn.init.normal_(module.weight, std=0.02)

    def forward(self, rtg: torch.Tensor, states: torch.Tensor, actions: torch.Tensor, timesteps: torch.Tensor) -> DTOutput:
        """rtg [B, L, 1] (scaled), states [B, L, obs] (normalised), actions [B, L, act], timesteps [B, L] int64; L <= H.

        Padding goes on the right of a window: causal attention means valid positions never
        see it, so no padding mask is needed (padded positions are excluded from losses).
        """
        b, L, _ = states.shape
        if L > self.shape.context:
            raise ValueError(f"window of {L} steps is longer than the context H={self.shape.context}")
        time = self.embed_timestep(timesteps.clamp(0, self.shape.max_timestep - 1))
        tokens = torch.stack([self.embed_rtg(rtg) + time, self.embed_state(states) + time, self.embed_action(actions) + time], dim=2)
        x = self.drop(self.embed_ln(tokens.reshape(b, 3 * L, -1)))
        for block in self.blocks:
            x = block(x, self.causal_mask)
        hidden = self.ln_f(x).reshape(b, L, 3, -1)[:, :, 1]
        mu = self.mu_head(hidden)
        lo, hi = self.shape.log_std_min, self.shape.log_std_max
        log_std = lo + 0.5 * (hi - lo) * (torch.tanh(self.log_std_head(hidden)) + 1.0)
        return DTOutput(hidden, mu, log_std)


LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def gaussian_log_prob(actions: torch.Tensor, mu: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """log N(a; μ, σ²) summed over action dims: [..., act] -> [...]."""
    return (-0.5 * ((actions - mu) / log_std.exp()) ** 2 - log_std - LOG_SQRT_2PI).sum(-1)


def gaussian_entropy(log_std: torch.Tensor) -> torch.Tensor:
    """Entropy of the diagonal Gaussian, Σ_d (log σ_d + ½ log 2πe): [..., act] -> [...]."""
    return (log_std + 0.5 + LOG_SQRT_2PI).sum(-1)
