"""ReLo (Sujit et al. 2023, "Prioritizing Samples in Reinforcement Learning with Reducible Loss")
on the DT learner: prioritised replay over the windows of D with priority = the window's
reducible loss, the loss under the online DT minus the loss under a lagged target DT,

    ReLo(w) = NLL_θ(w) − NLL_θ̄(w),      p(w) = max(ReLo(w), 0) + ε,

sampling P(w) = p(w)^α / Σ_u p(u)^α and correcting with the prioritised-replay importance
weights ω(w) = (|D| P(w))^(−β), β annealed linearly from `relo_beta` to 1 over the online
updates (self-normalised in the batch). New windows enter with the running maximum priority;
priorities of a batch's windows are refreshed every time they are drawn, from both nets in eval
mode before the gradient step. The target DT θ̄ is a Polyak average of the online DT
(θ̄ ← τθ + (1−τ)θ̄ after every update). See methods/README.md for how this maps the original
off-policy method (TD loss, DQN/SAC target network) onto the DT's NLL.

With `log_selection_diagnostics: true`, every K updates it writes a selection.csv row for its
top-k prioritised windows of a uniform pool of N, embedded like E²DT's pool.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from harness.method_config import require
from methods.dt.learner import DTLearner, UpdateStats
from methods.dt.model import DecisionTransformer
from methods.dt.replay import BufferChange, ReplayBuffer, WindowBatch
from methods.dt.sampling.pool_signals import draw_pool, score_pool, sigma_of, subset_size
from methods.dt.sampling.quality_only import top_k_by_quality
from methods.dt.sampling.sampler_api import ExperienceSampler, SampledBatch, SelectionLogger, seed_sequence
from methods.dt.sampling.selection_record import log_refresh_row
from methods.dt.sampling.uniform import check_selection_config


def reducible_loss_priorities(online_nll: np.ndarray, target_nll: np.ndarray, eps: float) -> np.ndarray:
    """p(w) = max(NLL_online(w) − NLL_target(w), 0) + ε."""
    return np.maximum(np.asarray(online_nll, dtype=np.float64) - np.asarray(target_nll, dtype=np.float64), 0.0) + float(eps)


def prioritised_probabilities(priorities: np.ndarray, alpha: float) -> np.ndarray:
    """P(w) = p(w)^α / Σ_u p(u)^α."""
    scaled = np.asarray(priorities, dtype=np.float64) ** float(alpha)
    return scaled / scaled.sum()


def importance_weights(probabilities: np.ndarray, buffer_size: int, beta: float) -> np.ndarray:
    """ω = (|D| P)^(−β) / max(ω) (prioritised experience replay's correction)."""
    w = (float(buffer_size) * np.asarray(probabilities, dtype=np.float64)) ** (-float(beta))
    return w / w.max()


class ReLoSampler(ExperienceSampler):
    name = "relo"
    rng_stream = "relo"

    def __init__(self, cfg: dict[str, Any], seed: int, n_stages: int, log_selection: SelectionLogger | None = None) -> None:
        super().__init__(cfg, seed, n_stages, log_selection)
        self.diag_rng = seed_sequence(seed, f"sampler/{self.name}/diagnostics")
        self.priorities: np.ndarray | None = None  # [|D|], aligned with the buffer's window ids
        self.max_priority = 1.0
        self.target: DecisionTransformer | None = None
        self._target_state: dict[str, torch.Tensor] | None = None
        self.planned_updates = 0
        self.refreshes = 0
        self.last_probabilities: np.ndarray | None = None
        self.last_priorities: np.ndarray | None = None

    @classmethod
    def check_config(cls, cfg: dict[str, Any]) -> None:
        if cfg.get("log_selection_diagnostics"):
            check_selection_config(cfg)
        require(cfg, "relo_alpha", float(cfg["relo_alpha"]) >= 0.0, "an exponent >= 0")
        require(cfg, "relo_beta", 0.0 <= float(cfg["relo_beta"]) <= 1.0, "an exponent in [0, 1]")
        require(cfg, "relo_tau", 0.0 < float(cfg["relo_tau"]) <= 1.0, "a Polyak rate in (0, 1]")
        require(cfg, "relo_eps", float(cfg["relo_eps"]) > 0.0, "a priority floor > 0")

    def set_schedule(self, planned_updates: int) -> None:
        self.planned_updates = int(planned_updates)

    def beta(self, update: int) -> float:
        beta0 = float(self.cfg["relo_beta"])
        if self.planned_updates <= 0:
            return beta0
        return beta0 + (1.0 - beta0) * min(1.0, update / self.planned_updates)

    def _ensure(self, buffer: ReplayBuffer, learner: DTLearner) -> None:
        if self.priorities is None:
            self.priorities = np.full(buffer.n_windows, self.max_priority)
        if self.target is None:
            self.target = learner.copy_model()
            if self._target_state is not None:
                self.target.load_state_dict(self._target_state)
                self._target_state = None

    def on_buffer_change(self, buffer: ReplayBuffer, change: BufferChange) -> None:
        if self.priorities is None:
            self.priorities = np.full(buffer.n_windows, self.max_priority)
            return
        kept = self.priorities[change.evicted_windows :]
        self.priorities = np.concatenate([kept, np.full(change.added_windows, self.max_priority)])
        assert len(self.priorities) == buffer.n_windows

    def sample(self, buffer: ReplayBuffer, learner: DTLearner, batch_size: int, update: int) -> SampledBatch:
        self._ensure(buffer, learner)
        assert self.priorities is not None and self.target is not None
        if self.cfg.get("log_selection_diagnostics") and update % int(self.cfg["K"]) == 0:
            self.log_diagnostics(buffer, learner, update)
        probs = prioritised_probabilities(self.priorities, float(self.cfg["relo_alpha"]))
        cdf = np.cumsum(probs)
        ids = np.minimum(np.searchsorted(cdf, self.rng.random(batch_size) * cdf[-1], side="right"), len(probs) - 1).astype(np.int64)
        weights = importance_weights(probs[ids], buffer.n_windows, self.beta(update))
        windows = buffer.windows(ids)
        fresh = reducible_loss_priorities(learner.eval_window_nll(windows), learner.eval_window_nll(windows, self.target), float(self.cfg["relo_eps"]))
        self.priorities[ids] = fresh
        self.max_priority = max(self.max_priority, float(fresh.max()))
        self.last_probabilities, self.last_priorities = probs[ids], fresh
        return SampledBatch(ids, weights / weights.mean())

    def after_update(self, buffer: ReplayBuffer, learner: DTLearner, batch: SampledBatch, windows: WindowBatch, stats: UpdateStats) -> None:
        assert self.target is not None
        tau = float(self.cfg["relo_tau"])
        with torch.no_grad():
            for p_t, p in zip(self.target.parameters(), learner.model.parameters(), strict=True):
                p_t.mul_(1.0 - tau).add_(p.detach(), alpha=tau)

    def log_diagnostics(self, buffer: ReplayBuffer, learner: DTLearner, update: int) -> None:
        assert self.priorities is not None
        started = time.perf_counter()
        pool = draw_pool(buffer.n_windows, int(self.cfg["N"]), self.diag_rng)
        k = subset_size(self.cfg, len(pool))
        signals = score_pool(buffer, learner, pool, self.cfg, self.diag_rng, self.n_stages, with_quality=False)
        t = time.perf_counter()
        selected = np.sort(top_k_by_quality(self.priorities[pool], k))
        signals.timings["dpp_s"] = time.perf_counter() - t
        sigma = sigma_of(self.cfg, signals.z, self.diag_rng)
        signals.timings["refresh_s"] = time.perf_counter() - started
        log_refresh_row(self, update, buffer, signals, selected, sigma)
        self.refreshes += 1

    def state_dict(self) -> dict[str, Any]:
        target = self.target.state_dict() if self.target is not None else self._target_state
        return super().state_dict() | {
            "diag_rng": self.diag_rng.bit_generator.state,
            "priorities": None if self.priorities is None else self.priorities.copy(),
            "max_priority": self.max_priority,
            "target": None if target is None else {k: v.detach().cpu().clone() for k, v in target.items()},
            "refreshes": self.refreshes,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.diag_rng.bit_generator.state = state["diag_rng"]
        self.priorities = None if state["priorities"] is None else np.asarray(state["priorities"], dtype=np.float64).copy()
        self.max_priority = float(state["max_priority"])
        self.target, self._target_state = None, state["target"]
        self.refreshes = int(state["refreshes"])
