"""One row of selection.csv: what a sampler selected at a refresh (or, for the uniform and ReLo
samplers, a comparable draw every K updates), in the columns of SELECTION_COLUMNS.

Columns (besides env_steps and wall_s, which the harness adds first):
  sampler           which selector: uniform, e2dt, quality_only, diversity_only, relo
  refresh           0, 1, 2, ... per run
  update            the sampler's update counter at the refresh (online updates)
  buffer_windows    |D|, windows in the replay buffer
  buffer_trajectories
  N, k              pool size and subset size |Y|
  sigma             the RBF bandwidth used (median heuristic on the pool, or the fixed value)
  embed_s           wall time of the embedding pass z(w) over the pool (eval mode)
  uncertainty_s     wall time of the M MC-dropout passes (0 when not run)
  quality_s         wall time of the rest of q(w): RTG quantiles, stage labels, rarity (and K-means)
  dpp_s             wall time of the subset choice (greedy k-DPP, top-k, uniform or top-priority pick)
  refresh_s         wall time of the whole refresh, pool gathering included
  q_mean_Y, q_mean_pool             mean composite quality q of Y and of the pool (blank where q is not computed)
  rtg_quantile_mean_Y, rtg_quantile_mean_pool   mean RTG-quantile score (always computed)
  uncertainty_mean_Y, uncertainty_mean_pool     mean normalised MC-dropout uncertainty (blank where not computed)
  rarity_mean_Y, rarity_mean_pool   mean stage-rarity score (always computed, on the stage labels used)
  diversity         exp(log det(S_Y) / |Y|), S the RBF similarity of Y's embeddings at sigma
  redundancy        fraction of Y with another member at S_ij >= redundancy_threshold
  log_det_L         log det L_Y of the joint kernel (k-DPP samplers; blank otherwise)
  is_exponent       β of the importance weights ω^β at this refresh (mixed-replay samplers; blank otherwise)
  y_weight_share    Y's expected share of a batch's loss weight under those weights (blank otherwise)
  batch_ess         the batch's expected effective sample size (Σω)²/Σω² (blank otherwise)
  stage_hist_Y, stage_hist_pool     counts per env stage 0..n_stages-1 as "c0;c1;...", the stage of a
                    window being that of its last valid step
  stages_covered_Y  number of env stages with at least one window in Y
"""

from __future__ import annotations

from typing import Any

import numpy as np

from methods.selection import selection_diagnostics as diag

SELECTION_COLUMNS = (
    "sampler", "refresh", "update", "buffer_windows", "buffer_trajectories", "N", "k", "sigma",
    "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s",
    "q_mean_Y", "q_mean_pool", "rtg_quantile_mean_Y", "rtg_quantile_mean_pool",
    "uncertainty_mean_Y", "uncertainty_mean_pool", "rarity_mean_Y", "rarity_mean_pool",
    "diversity", "redundancy", "log_det_L", "is_exponent", "y_weight_share", "batch_ess", "stage_hist_Y", "stage_hist_pool", "stages_covered_Y",
)  # fmt: skip


def _hist(labels: np.ndarray, n: int) -> str:
    lab = np.asarray(labels, dtype=np.int64)
    counts = diag.stage_histogram(lab, max(n, int(lab.max()) + 1 if lab.size else n))
    return ";".join(str(int(c)) for c in counts)


def _mean(x: np.ndarray | None, rows: np.ndarray | slice = slice(None)) -> float | str:
    return "" if x is None else float(np.mean(np.asarray(x)[rows]))


def selection_row(
    *,
    sampler: str,
    refresh: int,
    update: int,
    buffer_windows: int,
    buffer_trajectories: int,
    z: np.ndarray,
    selected: np.ndarray,
    sigma: float,
    env_stages: np.ndarray,
    n_stages: int,
    redundancy_threshold: float,
    timings: dict[str, float],
    rtg_quantile: np.ndarray,
    rarity: np.ndarray,
    quality: np.ndarray | None = None,
    uncertainty: np.ndarray | None = None,
    log_det_L: float | None = None,
    is_exponent: float | None = None,
    y_weight_share: float | None = None,
    batch_ess: float | None = None,
) -> dict[str, Any]:
    """The row for a pool with embeddings z [N, d] of which positions `selected` form Y."""
    sel = np.asarray(selected, dtype=np.int64)
    z_y = z[sel]
    stages_y = env_stages[sel]
    row = {
        "sampler": sampler,
        "refresh": refresh,
        "update": update,
        "buffer_windows": buffer_windows,
        "buffer_trajectories": buffer_trajectories,
        "N": int(len(z)),
        "k": int(len(sel)),
        "sigma": float(sigma),
        "embed_s": round(timings.get("embed_s", 0.0), 6),
        "uncertainty_s": round(timings.get("uncertainty_s", 0.0), 6),
        "quality_s": round(timings.get("quality_s", 0.0), 6),
        "dpp_s": round(timings.get("dpp_s", 0.0), 6),
        "refresh_s": round(timings.get("refresh_s", 0.0), 6),
        "q_mean_Y": _mean(quality, sel),
        "q_mean_pool": _mean(quality),
        "rtg_quantile_mean_Y": _mean(rtg_quantile, sel),
        "rtg_quantile_mean_pool": _mean(rtg_quantile),
        "uncertainty_mean_Y": _mean(uncertainty, sel),
        "uncertainty_mean_pool": _mean(uncertainty),
        "rarity_mean_Y": _mean(rarity, sel),
        "rarity_mean_pool": _mean(rarity),
        "diversity": float(diag.diversity(z_y, sigma)),
        "redundancy": float(diag.redundancy(z_y, sigma, redundancy_threshold)),
        "log_det_L": "" if log_det_L is None else float(log_det_L),
        "is_exponent": "" if is_exponent is None else float(is_exponent),
        "y_weight_share": "" if y_weight_share is None else float(y_weight_share),
        "batch_ess": "" if batch_ess is None else float(batch_ess),
        "stage_hist_Y": _hist(stages_y, n_stages),
        "stage_hist_pool": _hist(env_stages, n_stages),
        "stages_covered_Y": int(len(np.unique(stages_y[stages_y >= 0]))),
    }
    return {k: row[k] for k in SELECTION_COLUMNS}


def log_refresh_row(sampler: Any, update: int, buffer: Any, signals: Any, selected: np.ndarray, sigma: float, **extra: Any) -> None:
    """Write one selection.csv row for a refresh of `sampler` (its name, refresh count, stage count,
    config and logger) over the pool `signals`, with the columns every sampler shares plus `extra`."""
    sampler.log_selection(
        **selection_row(
            sampler=sampler.name,
            refresh=sampler.refreshes,
            update=update,
            buffer_windows=buffer.n_windows,
            buffer_trajectories=buffer.n_trajectories,
            z=signals.z,
            selected=selected,
            sigma=sigma,
            env_stages=signals.env_stages,
            n_stages=sampler.n_stages,
            redundancy_threshold=float(sampler.cfg["redundancy_threshold"]),
            timings=signals.timings,
            rtg_quantile=signals.rtg_quantile,
            rarity=signals.rarity,
            **extra,
        )
    )
