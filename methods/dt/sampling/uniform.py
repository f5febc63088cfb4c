"""Uniform replay over every window of the replay buffer D (the paper's DT baseline and its
"Uniform Replay" ablation): B windows i.i.d. uniform over D, ω_i = 1.

With `log_selection_diagnostics: true`, every K updates it also writes a selection.csv row for a
*uniform* "selection": a uniform pool of N windows, k = round(k_over_n·N) of them drawn uniformly
without replacement, embedded by the DT the same way E²DT embeds its pool, so the ablation
table's Uniform row has the same diversity / redundancy / stage-coverage columns. This uses its
own random stream, so turning it on or off does not change the training batches. Its cost is one
eval-mode forward pass over N windows every K updates (no MC-dropout, no DPP).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from harness.method_config import require
from harness.run_profile import section
from methods.dt.learner import DTLearner
from methods.dt.replay import ReplayBuffer
from methods.dt.sampling.pool_signals import draw_pool, score_pool, sigma_of, subset_size
from methods.dt.sampling.sampler_api import ExperienceSampler, SampledBatch, SelectionLogger, seed_sequence
from methods.dt.sampling.selection_record import log_refresh_row


def check_selection_config(cfg: dict[str, Any]) -> None:
    """The keys every selection (or diagnostics) row depends on."""
    for key in ("N", "K"):
        require(cfg, key, isinstance(cfg.get(key), int) and cfg[key] >= (2 if key == "N" else 1), "an integer >= 2" if key == "N" else "an integer >= 1")
    require(cfg, "k_over_n", 0.0 < float(cfg["k_over_n"]) <= 1.0, "a fraction in (0, 1]")
    require(cfg, "redundancy_threshold", 0.0 < float(cfg["redundancy_threshold"]) <= 1.0, "a similarity in (0, 1]")
    require(cfg, "gamma", 0.0 <= float(cfg["gamma"]) <= 1.0, "a discount in [0, 1]")
    require(cfg, "stage_smoothing", float(cfg["stage_smoothing"]) >= 0.0, "a count >= 0")
    sigma = cfg["sigma"]
    if isinstance(sigma, str) and sigma.strip().lower() != "median":
        try:
            sigma = float(sigma)
        except ValueError:
            sigma = -1.0
    require(cfg, "sigma", isinstance(sigma, str) or (isinstance(sigma, int | float) and float(sigma) > 0), "median, or a bandwidth > 0")
    require(cfg, "median_max_points", isinstance(cfg.get("median_max_points"), int) and cfg["median_max_points"] >= 2, "an integer >= 2")


class UniformSampler(ExperienceSampler):
    name = "uniform"
    rng_stream = "uniform"

    def __init__(self, cfg: dict[str, Any], seed: int, n_stages: int, log_selection: SelectionLogger | None = None) -> None:
        super().__init__(cfg, seed, n_stages, log_selection)
        self.diag_rng = seed_sequence(seed, f"sampler/{self.name}/diagnostics")
        self.refreshes = 0

    @classmethod
    def check_config(cls, cfg: dict[str, Any]) -> None:
        if cfg.get("log_selection_diagnostics"):
            check_selection_config(cfg)

    def sample(self, buffer: ReplayBuffer, learner: DTLearner, batch_size: int, update: int) -> SampledBatch:
        if self.cfg.get("log_selection_diagnostics") and update % int(self.cfg["K"]) == 0:
            self.log_diagnostics(buffer, learner, update)
        return super().sample(buffer, learner, batch_size, update)

    def log_diagnostics(self, buffer: ReplayBuffer, learner: DTLearner, update: int) -> None:
        with section("sampler_other"):  # a diagnostics refresh: timed as a sampler refresh
            self._log_diagnostics(buffer, learner, update)

    def _log_diagnostics(self, buffer: ReplayBuffer, learner: DTLearner, update: int) -> None:
        started = time.perf_counter()
        pool = draw_pool(buffer.n_windows, int(self.cfg["N"]), self.diag_rng)
        k = subset_size(self.cfg, len(pool))
        signals = score_pool(buffer, learner, pool, self.cfg, self.diag_rng, self.n_stages, with_quality=False)
        t = time.perf_counter()
        selected = np.sort(self.diag_rng.choice(len(pool), size=k, replace=False))
        signals.timings["dpp_s"] = time.perf_counter() - t
        sigma = sigma_of(self.cfg, signals.z, self.diag_rng)
        signals.timings["refresh_s"] = time.perf_counter() - started
        log_refresh_row(self, update, buffer, signals, selected, sigma)
        self.refreshes += 1

    def state_dict(self) -> dict[str, Any]:
        return super().state_dict() | {"diag_rng": self.diag_rng.bit_generator.state, "refreshes": self.refreshes}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.diag_rng.bit_generator.state = state["diag_rng"]
        self.refreshes = int(state["refreshes"])
