"""How the DT explores in its online rollouts, decoupled from the action loss's σ.

The evaluation always acts with the mean action μ. An online rollout acts with

    a_t = clip(μ_t + σ ⊙ ε_t, -1, 1),   ε_t = ρ·ε_{t-1} + √(1-ρ²)·ξ_t,   ξ_t ~ N(0, I),   ε_0 = ξ_0

in a share of its episodes (the others act with μ, like the evaluation):

- `rollout_noise`: `added` (the formula above) or `policy`: sample N(μ, σ_θ²) from the policy head
  itself (the behaviour before these settings existed; with `action_loss: nll_fixed_sigma` that is
  σ = exp(fixed_log_std) on every dimension, gripper included; the σ settings below are then unused);
- `rollout_noise_std`: σ on every action dimension (0: deterministic rollouts, which explore only
  through their return target), or `rollout_noise_std_per_dim`: a list with one σ per dimension
  (e.g. 0 on the gripper), which takes precedence when set;
- `rollout_noise_correlation`: ρ in [0, 1), the AR(1) coefficient of the noise over an episode's
  steps (0: white noise; near 1: slow drifts, which change a trajectory without jittering it);
- `rollout_noise_episodes`: the share of rollout episodes that get noise (1: all).

Its random numbers come from a stream of their own (checkpointed), never from torch's global
generator, so the noise setting changes nothing but the rollouts (the `policy` mode keeps
torch's generator, as before, so records made before these settings reproduce).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from harness.errors import UserError
from harness.method_config import is_number, require, require_number

NOISE_KINDS = ("added", "policy")


def check_exploration_config(cfg: dict[str, Any]) -> None:
    require(cfg, "rollout_noise", cfg.get("rollout_noise") in NOISE_KINDS, ", ".join(NOISE_KINDS))
    require_number(cfg, "rollout_noise_std", 0.0)
    per_dim = cfg.get("rollout_noise_std_per_dim")
    ok = per_dim is None or (isinstance(per_dim, list) and len(per_dim) > 0 and all(is_number(v) and v >= 0 for v in per_dim))
    require(cfg, "rollout_noise_std_per_dim", ok, "null, or a list of numbers >= 0 (one per action dimension)")
    require_number(cfg, "rollout_noise_correlation", 0.0, 1.0, high_open=True)
    require_number(cfg, "rollout_noise_episodes", 0.0, 1.0)


class RolloutExploration:
    """The exploration of one run's online rollouts: which episodes get noise, and the noise."""

    def __init__(self, cfg: dict[str, Any], act_dim: int, rng: np.random.Generator) -> None:
        self.from_policy = cfg["rollout_noise"] == "policy"
        per_dim = cfg.get("rollout_noise_std_per_dim")
        if per_dim is not None and len(per_dim) != act_dim:
            raise UserError(f"method config: rollout_noise_std_per_dim={per_dim!r} has {len(per_dim)} values but the task has {act_dim} action dimensions (valid: a list of {act_dim}, or null)")
        sigma = np.full(act_dim, float(cfg["rollout_noise_std"])) if per_dim is None else np.asarray(per_dim, dtype=np.float64)
        self.sigma = np.zeros(act_dim) if self.from_policy else sigma
        self.correlation = float(cfg["rollout_noise_correlation"])
        self.episode_share = float(cfg["rollout_noise_episodes"])
        self.rng = rng
        self.noisy = False  # this episode gets noise
        self._eps: np.ndarray | None = None

    @property
    def deterministic(self) -> bool:
        return not self.from_policy and not np.any(self.sigma > 0)

    def start_episode(self) -> None:
        """Draw whether the episode about to start gets noise (one draw per episode, always)."""
        draw = float(self.rng.random())
        self.noisy = draw < self.episode_share and not self.deterministic
        self._eps = None

    def act(self, mu: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
        """The rollout action before clipping, from the head's mean and log σ at this step."""
        if not self.noisy:
            return mu
        if self.from_policy:
            return mu + log_std.exp() * torch.randn_like(mu)
        xi = self.rng.standard_normal(self.sigma.shape)
        rho = self.correlation
        self._eps = xi if self._eps is None else rho * self._eps + math.sqrt(1.0 - rho * rho) * xi
        return mu + torch.as_tensor(self.sigma * self._eps, dtype=mu.dtype, device=mu.device)

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state, "noisy": self.noisy}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
        self.noisy = bool(state["noisy"])
