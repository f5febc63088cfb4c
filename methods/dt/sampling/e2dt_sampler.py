"""The E²DT experience sampler (paper, Algorithm 1): every K updates, or whenever the selected set
Y is empty, draw a candidate pool C of N windows uniformly from the replay buffer D, score it with
the DT's own signals (latent embeddings z(w), RTG quantile, MC-dropout uncertainty, stage rarity),
build the joint kernel L = Q^½ S Q^½ + λI and select |Y| = k = round(k_over_n·N) windows by greedy
MAP k-DPP inference (`greedy_kdpp_map`, kernel columns on demand, never N×N). Each batch is then a
debiased mixed replay: ⌊ηB⌋ windows uniform from Y, the rest uniform from D, with the importance
weights ω_i ∝ 1/p_i of `debiased_weights` (stratified η_eff = ⌊ηB⌋/B, self-normalised in the batch).

The ablations subclass this and override exactly one step: `select` (quality-only: top-k by q,
no DPP) or `selection_quality` (diversity-only: q ≡ 1 in the kernel). Every refresh writes one
selection.csv row (columns: methods/dt/sampling/selection_record.py).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from harness.errors import UserError
from harness.method_config import require
from harness.run_profile import section
from methods.dt.learner import DTLearner
from methods.dt.replay import ReplayBuffer
from methods.dt.sampling.pool_signals import PoolSignals, draw_pool, score_pool, sigma_of, subset_size
from methods.dt.sampling.sampler_api import ExperienceSampler, SampledBatch, SelectionLogger, seed_sequence
from methods.dt.sampling.selection_record import log_refresh_row
from methods.dt.sampling.uniform import check_selection_config
from methods.selection.debiased_weights import annealed_exponent, debiased_weights, expected_weight_share, mixed_batch_indices
from methods.selection.joint_kernel import joint_kernel_submatrix
from methods.selection.kdpp_greedy import greedy_kdpp_map
from methods.selection.quality import check_quality_weights


class E2DTSampler(ExperienceSampler):
    name = "e2dt"
    rng_stream = "e2dt"  # shared by the ablations: same seed, same first pool

    def __init__(self, cfg: dict[str, Any], seed: int, n_stages: int, log_selection: SelectionLogger | None = None) -> None:
        super().__init__(cfg, seed, n_stages, log_selection)
        self.aux_rng = seed_sequence(seed, f"sampler/{self.rng_stream}/aux")  # median subsample, K-means
        self.selected_refs = np.zeros((0, 2), dtype=np.int64)  # Y as (trajectory uid, start)
        self.refreshes = 0
        self.last_refresh_update = -1
        self.last_signals: PoolSignals | None = None  # the latest pool (for tests and benchmarks)
        self.last_selected: np.ndarray | None = None  # pool positions of Y at the latest refresh
        self.planned_updates = 0  # online updates the run plans (the β anneal runs over them)

    @classmethod
    def check_config(cls, cfg: dict[str, Any]) -> None:
        check_selection_config(cfg)
        try:
            check_quality_weights(cfg["alpha"], cfg["beta"], cfg["zeta"])
        except ValueError as exc:
            raise UserError(f"method config: alpha + beta + zeta must be 1 with each >= 0: {exc}") from None
        require(cfg, "eta", 0.0 <= float(cfg["eta"]) < 1.0, "a fraction in [0, 1) (η = 1 would never draw outside Y, so the weights could not debias)")
        require(cfg, "lam", float(cfg["lam"]) >= 0.0, "a regulariser >= 0")
        require(cfg, "mc_passes", isinstance(cfg.get("mc_passes"), int) and cfg["mc_passes"] >= 2, "an integer >= 2 (MC-dropout needs two passes for a covariance)")
        require(cfg, "stage_source", cfg.get("stage_source") in ("env", "kmeans"), "env, kmeans")
        require(cfg, "kmeans_stages", isinstance(cfg.get("kmeans_stages"), int) and cfg["kmeans_stages"] >= 0, "an integer >= 0 (0: the task's number of stages)")
        require(cfg, "self_normalise", isinstance(cfg.get("self_normalise"), bool), "true, false")
        require(cfg, "is_exponent", 0.0 <= float(cfg["is_exponent"]) <= 1.0, "a float in [0, 1] (1: the paper's weights, 0: all ω = 1)")
        start = cfg.get("is_exponent_start")
        require(cfg, "is_exponent_start", start is None or (not isinstance(start, str) and 0.0 <= float(start) <= 1.0), "null (no anneal) or a float in [0, 1]")

    def set_schedule(self, planned_updates: int) -> None:
        self.planned_updates = int(planned_updates)

    def exponent(self, update: int) -> float:
        """β at this update: `is_exponent`, or its linear anneal from `is_exponent_start`."""
        start = self.cfg.get("is_exponent_start")
        progress = update / self.planned_updates if self.planned_updates > 0 else 1.0
        return annealed_exponent(float(self.cfg["is_exponent"]), None if start is None else float(start), progress)

    # the steps an ablation may replace
    def selection_quality(self, q: np.ndarray) -> np.ndarray:
        """The quality that enters the kernel (E²DT: q itself)."""
        return q

    def select(self, z: np.ndarray, q: np.ndarray, k: int, sigma: float) -> np.ndarray:
        """Pool positions of Y: greedy MAP k-DPP on L = Q^½ S Q^½ + λI."""
        return greedy_kdpp_map(z, self.selection_quality(q), k, sigma, float(self.cfg["lam"])).indices

    # the refresh
    def refresh(self, buffer: ReplayBuffer, learner: DTLearner, update: int) -> np.ndarray:
        with section("sampler_other"):
            return self._refresh(buffer, learner, update)

    def _refresh(self, buffer: ReplayBuffer, learner: DTLearner, update: int) -> np.ndarray:
        started = time.perf_counter()
        pool = draw_pool(buffer.n_windows, int(self.cfg["N"]), self.rng)
        k = subset_size(self.cfg, len(pool))
        signals = score_pool(buffer, learner, pool, self.cfg, self.aux_rng, self.n_stages, with_quality=True)
        assert signals.quality is not None
        t = time.perf_counter()
        sigma = sigma_of(self.cfg, signals.z, self.aux_rng)
        with section("sampler_kdpp"):
            selected = np.asarray(self.select(signals.z, signals.quality, k, sigma), dtype=np.int64)
        signals.timings["dpp_s"] = time.perf_counter() - t
        self.selected_refs = buffer.refs(pool[selected])
        signals.timings["refresh_s"] = time.perf_counter() - started
        lam = float(self.cfg["lam"])
        sign, log_det = np.linalg.slogdet(joint_kernel_submatrix(signals.z, signals.quality, selected, sigma, lam)) if len(selected) else (1.0, 0.0)
        beta = self.exponent(update)
        y_share, ess = expected_weight_share(int(self.cfg["batch_size"]), float(self.cfg["eta"]), len(selected), buffer.n_windows, beta)
        log_refresh_row(
            self, update, buffer, signals, selected, sigma, quality=signals.quality, uncertainty=signals.uncertainty,
            log_det_L=float(log_det) if sign > 0 else float("-inf"), is_exponent=beta, y_weight_share=y_share, batch_ess=ess,
        )  # fmt: skip
        self.refreshes += 1
        self.last_refresh_update = update
        self.last_signals, self.last_selected = signals, selected
        return pool[selected]

    def sample(self, buffer: ReplayBuffer, learner: DTLearner, batch_size: int, update: int) -> SampledBatch:
        y = buffer.ids_of(self.selected_refs)
        if len(y) == 0 or (update % int(self.cfg["K"]) == 0 and update != self.last_refresh_update):
            y = self.refresh(buffer, learner, update)
        eta = float(self.cfg["eta"])
        ids = mixed_batch_indices(self.rng, y, buffer.n_windows, batch_size, eta)
        weights = debiased_weights(ids, y, buffer.n_windows, eta, self_normalise=bool(self.cfg["self_normalise"]), exponent=self.exponent(update))
        return SampledBatch(ids, weights, np.isin(ids, y))

    def state_dict(self) -> dict[str, Any]:
        return super().state_dict() | {
            "aux_rng": self.aux_rng.bit_generator.state,
            "selected_refs": self.selected_refs.copy(),
            "refreshes": self.refreshes,
            "last_refresh_update": self.last_refresh_update,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.aux_rng.bit_generator.state = state["aux_rng"]
        self.selected_refs = np.asarray(state["selected_refs"], dtype=np.int64).reshape(-1, 2)
        self.refreshes = int(state["refreshes"])
        self.last_refresh_update = int(state["last_refresh_update"])
