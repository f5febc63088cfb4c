"""A candidate pool C of windows: drawing it (draw_pool, subset_size, sigma_of) and the DT's
signals on it (score_pool): embeddings z(w), the RTG-quantile score, stage labels and rarity,
MC-dropout uncertainty and the composite quality q(w), with the wall time of each stage. Shared
by the E²DT sampler (and its ablations) and by the diagnostics rows of the uniform and ReLo
samplers."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.run_profile import section
from methods.dt.learner import DTLearner
from methods.dt.replay import ReplayBuffer, WindowBatch
from methods.selection import quality as qf
from methods.selection.joint_kernel import median_bandwidth


def draw_pool(n_windows: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """N distinct window ids drawn uniformly from D (all of D, in order, when |D| <= N)."""
    if n_windows <= size:
        return np.arange(n_windows, dtype=np.int64)
    return np.sort(rng.choice(n_windows, size=size, replace=False)).astype(np.int64)


def subset_size(cfg: dict[str, Any], pool: int) -> int:
    """k = round(k_over_n · N) on the actual pool, at least 1 and at most the pool."""
    return int(min(max(round(float(cfg["k_over_n"]) * pool), 1), pool))


def sigma_of(cfg: dict[str, Any], z: np.ndarray, rng: np.random.Generator) -> float:
    """`sigma: median` -> the median pairwise distance of the pool (on a subsample of
    `median_max_points`), otherwise the configured number."""
    value = cfg["sigma"]
    if isinstance(value, str) and value.strip().lower() == "median":
        return float(median_bandwidth(z, max_points=int(cfg["median_max_points"]), rng=rng)) if len(z) >= 2 else 1.0
    return float(value)


@dataclass
class PoolSignals:
    pool: np.ndarray  # [N] global window ids
    windows: WindowBatch
    z: np.ndarray  # [N, d] embeddings
    env_stages: np.ndarray  # [N] env stage φ(w) of each window (its last valid step)
    labels: np.ndarray  # [N] the stage labels behind the rarity score (env or K-means)
    rtg_quantile: np.ndarray  # [N] RTG~(w)
    rarity: np.ndarray  # [N] ρ~(w)
    uncertainty: np.ndarray | None = None  # [N] u~(w) (None where not computed)
    quality: np.ndarray | None = None  # [N] q(w) (None where not computed)
    timings: dict[str, float] = field(default_factory=dict)


def n_kmeans_clusters(cfg: dict[str, Any], n_stages: int) -> int:
    n = int(cfg.get("kmeans_stages", 0))
    return n if n > 0 else max(n_stages, 2)


def score_pool(
    buffer: ReplayBuffer,
    learner: DTLearner,
    pool: np.ndarray,
    cfg: dict[str, Any],
    rng: np.random.Generator,
    n_stages: int,
    with_quality: bool,
) -> PoolSignals:
    """Embed the pool; with `with_quality`, also the MC-dropout uncertainty (when β > 0), the stage
    labels of `stage_source` and q = α RTG~ + β u~ + ζ ρ~. Without it, only the cheap parts
    (RTG~ and the env-stage rarity), for diagnostics rows."""
    timings: dict[str, float] = {}
    windows = buffer.windows(pool)
    t = time.perf_counter()
    with section("sampler_embedding"):
        z = learner.embed(windows)
    timings["embed_s"] = time.perf_counter() - t
    uncertainty = None
    beta = float(cfg.get("beta", 0.0))
    if with_quality and beta > 0:
        t = time.perf_counter()
        with section("sampler_scoring"):
            means = learner.mc_action_means(windows, int(cfg["mc_passes"]))
            uncertainty = qf.normalised_uncertainty(qf.trace_of_covariance(means, windows.mask) / windows.lengths)
        timings["uncertainty_s"] = time.perf_counter() - t
    t = time.perf_counter()
    with section("sampler_scoring"):
        env_stages = windows.last_stage
        rtg_q = qf.rtg_quantile(qf.discounted_window_return(windows.rewards, float(cfg["gamma"]), windows.mask))
        labels = env_stages
        if with_quality and cfg.get("stage_source", "env") == "kmeans":
            labels = qf.kmeans_stage_labels(z, n_kmeans_clusters(cfg, n_stages), rng)
        rarity = qf.stage_rarity(labels, float(cfg["stage_smoothing"]))
        quality = None
        if with_quality:
            unc = uncertainty if uncertainty is not None else np.zeros(len(pool))
            quality = qf.composite_quality(rtg_q, unc, rarity, float(cfg["alpha"]), beta, float(cfg["zeta"]))
    timings["quality_s"] = time.perf_counter() - t
    return PoolSignals(pool, windows, z, env_stages, labels, rtg_q, rarity, uncertainty, quality, timings)
