"""The DT's action loss per step, one of four (setting `action_loss`; methods/README.md says why
the default is the default):

- `nll_learned_sigma`: ODT's Gaussian NLL  -log N(a; μ, σ²)  with the learned, state-dependent σ.
  The mean's gradient is ∝ 1/σ², so steps the model finds easy (small σ) dominate the batch:
  on the scripted logs the near-constant steps after success get ~20x the weight of the
  reach/grasp steps before it, and the hard phases are never learned (methods/README.md).
- `nll_fixed_sigma`: the same NLL with log σ fixed at `fixed_log_std` (the σ head is bypassed):
  equal weight on every step, a constant entropy, rollouts explore with that σ.
- `beta_nll`: β-NLL (Seitzer et al. 2022): the learned-σ NLL of each action dimension times
  stop-gradient(σ^(2β)), β = `beta_nll_exponent` (0: the NLL; 1: the mean gets the MSE gradient).
- `mse`: Σ_d (a_d − μ_d)² for the mean, plus the NLL of the detached mean for σ, so σ is still
  learned (rollout exploration, the entropy term, the NLL signals of the samplers).

Each returns [B, L]: the loss of every step, summed over action dimensions (padding included;
the learner masks it).
"""

from __future__ import annotations

from typing import Any

import torch

from methods.dt.model import LOG_SQRT_2PI

ACTION_LOSSES = ("nll_learned_sigma", "nll_fixed_sigma", "beta_nll", "mse")


def per_dim_nll(actions: torch.Tensor, mu: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
    """-log N(a_d; μ_d, σ_d²) per dimension: [..., act]."""
    return 0.5 * ((actions - mu) / log_std.exp()) ** 2 + log_std + LOG_SQRT_2PI


def step_loss(name: str, actions: torch.Tensor, mu: torch.Tensor, log_std: torch.Tensor, beta_nll_exponent: float = 0.5) -> torch.Tensor:
    """The per-step action loss `name` (one of ACTION_LOSSES): [B, L, act] inputs -> [B, L].

    For `nll_fixed_sigma` the model's log σ is already the fixed value (see `fixed_sigma_range`)."""
    if name in ("nll_learned_sigma", "nll_fixed_sigma"):
        return per_dim_nll(actions, mu, log_std).sum(-1)
    if name == "beta_nll":
        weight = (2.0 * beta_nll_exponent * log_std).exp().detach()
        return (weight * per_dim_nll(actions, mu, log_std)).sum(-1)
    if name == "mse":
        return ((actions - mu) ** 2).sum(-1) + per_dim_nll(actions, mu.detach(), log_std).sum(-1)
    raise ValueError(f"unknown action_loss {name!r} (valid: {', '.join(ACTION_LOSSES)})")


def log_std_range(cfg: dict[str, Any]) -> tuple[float, float]:
    """The model's log σ range: [log_std_min, log_std_max], or the single value `fixed_log_std`
    for `nll_fixed_sigma` (the squashed head then outputs exactly that value)."""
    if cfg.get("action_loss") == "nll_fixed_sigma":
        return float(cfg["fixed_log_std"]), float(cfg["fixed_log_std"])
    return float(cfg["log_std_min"]), float(cfg["log_std_max"])
