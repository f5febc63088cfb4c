"""Per-window quality q(w) of E²DT (paper, Sec. "Quality Evaluation").

    q(w) = α·RTG~(w) + β·u~(w) + ζ·ρ~(w),   α + β + ζ = 1,  α, β, ζ ≥ 0,

with every component in [0, 1], so q ∈ [0, 1]:

* RTG~(w): the empirical quantile, within the candidate pool, of the window's discounted
  return G(w) = Σ_{k<H} γ^k r_{t+k}                    (`discounted_window_return`, `rtg_quantile`);
* u~(w):   min–max normalised MC-dropout uncertainty u(w) = tr Cov_m[μ^(m)(w)]
                                                       (`trace_of_covariance`, `normalised_uncertainty`);
* ρ~(w):   stage rarity 1 − freq(φ(w)) / max_c freq(c), add-α smoothed counts
                                                       (`stage_rarity`; labels φ from the task or `kmeans_stage_labels`).

All functions are pure NumPy on one candidate pool (arrays indexed by pool position).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from methods.selection.joint_kernel import as_rng

__all__ = [
    "discounted_window_return",
    "rtg_quantile",
    "trace_of_covariance",
    "normalised_uncertainty",
    "stage_rarity",
    "kmeans_stage_labels",
    "check_quality_weights",
    "composite_quality",
]

WEIGHT_SUM_TOLERANCE = 1e-6


def _finite_1d(x: ArrayLike, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array over the pool, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def discounted_window_return(rewards: ArrayLike, gamma: float, valid_mask: ArrayLike | None = None) -> np.ndarray:
    """G(w) = Σ_{k=0}^{H-1} γ^k r_{t+k} for each window: rewards [N, H] → [N] (float64).

    `valid_mask` [N, H] (optional, bool) zeroes padded steps (e.g. windows that run past the
    end of an episode), so they add nothing to G.
    """
    r = np.asarray(rewards, dtype=np.float64)
    if r.ndim != 2:
        raise ValueError(f"rewards must be a 2-D array [N, H], got shape {r.shape}")
    gamma = float(gamma)
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma!r}")
    if valid_mask is not None:
        mask = np.asarray(valid_mask, dtype=bool)
        if mask.shape != r.shape:
            raise ValueError(f"valid_mask must have the shape of rewards {r.shape}, got {mask.shape}")
        r = np.where(mask, r, 0.0)
    if not np.all(np.isfinite(r)):
        raise ValueError("rewards contain NaN or inf")
    return r @ (gamma ** np.arange(r.shape[1], dtype=np.float64))


def rtg_quantile(returns: ArrayLike) -> np.ndarray:
    """RTG~(w): the empirical mid-rank quantile of G(w) within the pool, in [0, 1].

        RTG~(w) = (#{u: G(u) < G(w)} + (#{u: G(u) = G(w)} − 1)/2) / (N − 1)

    i.e. (mid-rank − 1)/(N − 1): the unique lowest return maps to 0, the unique highest to 1,
    tied returns share one value (the mean of their ranks), and the map is non-decreasing in
    G. A pool of one window, or of all-equal returns, gives 0.5. Only the order of the
    returns matters, so outliers and reward scale have no effect.
    """
    g = _finite_1d(returns, "returns")
    n = g.shape[0]
    if n == 0:
        return np.zeros(0)
    if n == 1:
        return np.full(1, 0.5)
    _, inverse, counts = np.unique(g, return_inverse=True, return_counts=True)
    below = np.concatenate([[0], np.cumsum(counts)[:-1]])
    mid = below + (counts - 1) / 2.0
    return mid[inverse] / (n - 1)


def trace_of_covariance(means: ArrayLike, valid_mask: ArrayLike | None = None) -> np.ndarray:
    """u(w) = tr Cov_m[μ^(m)(w)] from M stochastic passes: means [M, N, ...] → [N] (float64).

    The trailing dims of each window (e.g. H steps × action dim) are flattened into one
    vector μ^(m)(w) ∈ R^P; the trace of its covariance across the M passes is the sum of the
    per-coordinate variances, with the unbiased (M − 1) denominator:
        u(w) = Σ_p (1/(M−1)) Σ_m (μ_p^(m)(w) − μ̄_p(w))².
    `valid_mask` (optional, bool, shape a prefix of means.shape[1:], e.g. [N, H]) drops
    padded coordinates from the sum. Needs M ≥ 2. Accepts NumPy arrays or CPU torch tensors.
    """
    mu = np.asarray(means, dtype=np.float64)
    if mu.ndim < 2:
        raise ValueError(f"means must have shape [M, N, ...] (M passes), got {mu.shape}")
    m, n = mu.shape[0], mu.shape[1]
    if m < 2:
        raise ValueError(f"trace_of_covariance needs M >= 2 stochastic passes, got M={m}")
    if not np.all(np.isfinite(mu)):
        raise ValueError("means contain NaN or inf")
    var = mu.var(axis=0, ddof=1)  # [N, ...]
    if valid_mask is not None:
        mask = np.asarray(valid_mask, dtype=bool)
        if mask.shape != var.shape[: mask.ndim]:
            raise ValueError(f"valid_mask shape {mask.shape} must be a prefix of the per-window shape {var.shape}")
        var = var * mask.reshape(mask.shape + (1,) * (var.ndim - mask.ndim))
    return var.reshape(n, -1).sum(axis=1)


def normalised_uncertainty(u: ArrayLike) -> np.ndarray:
    """u~(w) = (u(w) − min u) / (max u − min u) over the pool, in [0, 1].

    If every window has the same uncertainty (max = min), every u~ is 0: no window is
    preferred for exploration.
    """
    arr = _finite_1d(u, "u")
    if arr.size == 0:
        return arr
    lo, hi = arr.min(), arr.max()
    if hi <= lo:
        return np.zeros_like(arr)
    return np.clip((arr - lo) / (hi - lo), 0.0, 1.0)


def stage_rarity(labels: ArrayLike, smoothing_alpha: float = 1.0) -> np.ndarray:
    """ρ~(w) = 1 − freq(φ(w)) / max_c freq(c), in [0, 1].

    freq_c = count_c + α over the stages c present in the pool (add-α smoothing, α =
    `smoothing_alpha` ≥ 0). The most frequent stage gets 0; rarer stages get more, and
    ρ~ is non-increasing in a stage's count (strictly decreasing between different counts).
    α > 0 damps the score of one-off stages (a stage seen once gets 1 − (1+α)/(max+α) rather
    than 1 − 1/max). A pool with a single stage gives all zeros.
    """
    lab = np.asarray(labels)
    if lab.ndim != 1:
        raise ValueError(f"labels must be a 1-D array over the pool, got shape {lab.shape}")
    alpha = float(smoothing_alpha)
    if not (math.isfinite(alpha) and alpha >= 0.0):
        raise ValueError(f"smoothing_alpha must be finite and >= 0, got {smoothing_alpha!r}")
    if lab.size == 0:
        return np.zeros(0)
    _, inverse, counts = np.unique(lab, return_inverse=True, return_counts=True)
    freq = counts.astype(np.float64) + alpha
    return 1.0 - freq[inverse] / freq.max()


def kmeans_stage_labels(z: ArrayLike, n_clusters: int, rng: np.random.Generator | int | None = None, n_iter: int = 50, tol: float = 1e-6) -> np.ndarray:
    """Stage labels φ(w) ∈ {0..K−1} by K-means (Lloyd) on embeddings z [N, d], k-means++ init.

    For pools without environment stage labels. Deterministic for a given `rng` (None = seed
    0). Empty clusters are re-seeded at the point farthest from its centroid. Stops after
    `n_iter` iterations or when no centroid moves by more than `tol` (relative to the data
    scale). Labels are renumbered in order of first appearance in the pool. K is capped at the
    number of distinct rows.
    """
    x = np.asarray(z, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"z must be a 2-D array [N, d], got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("z contains NaN or inf")
    n = x.shape[0]
    if not (isinstance(n_clusters, int | np.integer) and n_clusters >= 1):
        raise ValueError(f"n_clusters must be an integer >= 1, got {n_clusters!r}")
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    gen = as_rng(rng)
    n_distinct = np.unique(x, axis=0).shape[0]
    kk = int(min(n_clusters, n_distinct))
    sq = (x * x).sum(1)

    def sq_dist_to(centers: np.ndarray) -> np.ndarray:
        d2 = sq[:, None] + (centers * centers).sum(1)[None, :] - 2.0 * (x @ centers.T)
        return np.maximum(d2, 0.0)

    # k-means++ seeding
    centers = np.empty((kk, x.shape[1]))
    centers[0] = x[gen.integers(n)]
    closest = sq_dist_to(centers[:1])[:, 0]
    for c in range(1, kk):
        total = closest.sum()
        pick = gen.choice(n, p=closest / total) if total > 0 else gen.integers(n)
        centers[c] = x[pick]
        closest = np.minimum(closest, sq_dist_to(centers[c : c + 1])[:, 0])
    scale = max(float(np.sqrt(np.mean(sq))), 1e-12)
    labels = np.zeros(n, dtype=np.int64)
    for _ in range(n_iter):
        d2 = sq_dist_to(centers)
        labels = np.argmin(d2, axis=1)
        new_centers = centers.copy()
        counts = np.bincount(labels, minlength=kk)
        own = d2[np.arange(n), labels]
        for c in range(kk):
            if counts[c] > 0:
                new_centers[c] = x[labels == c].mean(0)
            else:
                far = int(np.argmax(own))
                new_centers[c] = x[far]
                own[far] = -1.0
        shift = float(np.max(np.linalg.norm(new_centers - centers, axis=1)))
        centers = new_centers
        if shift <= tol * scale:
            break
    labels = np.argmin(sq_dist_to(centers), axis=1)
    _, first = np.unique(labels, return_index=True)
    order = np.argsort(first)
    remap = np.zeros(kk, dtype=np.int64)
    remap[np.unique(labels)[order]] = np.arange(order.size)
    return remap[labels]


def check_quality_weights(alpha: float, beta: float, zeta: float) -> None:
    """Raise ValueError unless α, β, ζ ≥ 0 and |α + β + ζ − 1| ≤ 1e-6."""
    weights = (float(alpha), float(beta), float(zeta))
    if not all(math.isfinite(w) and w >= 0.0 for w in weights):
        raise ValueError(f"quality weights must be finite and >= 0, got alpha={alpha!r}, beta={beta!r}, zeta={zeta!r}")
    total = sum(weights)
    if abs(total - 1.0) > WEIGHT_SUM_TOLERANCE:
        raise ValueError(f"quality weights must sum to 1 (tolerance {WEIGHT_SUM_TOLERANCE:g}), got alpha={alpha!r} + beta={beta!r} + zeta={zeta!r} = {total!r}")


def composite_quality(rtg_q: ArrayLike, unc: ArrayLike, rarity: ArrayLike, alpha: float, beta: float, zeta: float) -> np.ndarray:
    """q(w) = α·RTG~(w) + β·u~(w) + ζ·ρ~(w) ∈ [0, 1] (float64).

    Checks the weights (`check_quality_weights`), that the three components have one shape,
    and that each lies in [0, 1] (up to 1e-9); the result is clipped to [0, 1] against rounding.
    """
    check_quality_weights(alpha, beta, zeta)
    parts = {"rtg_q": _finite_1d(rtg_q, "rtg_q"), "unc": _finite_1d(unc, "unc"), "rarity": _finite_1d(rarity, "rarity")}
    shapes = {name: p.shape for name, p in parts.items()}
    if len(set(shapes.values())) != 1:
        raise ValueError(f"quality components must have one shape, got {shapes}")
    for name, p in parts.items():
        if p.size and (p.min() < -1e-9 or p.max() > 1.0 + 1e-9):
            raise ValueError(f"{name} must lie in [0, 1], got range [{p.min()!r}, {p.max()!r}]")
    q = float(alpha) * parts["rtg_q"] + float(beta) * parts["unc"] + float(zeta) * parts["rarity"]
    return np.clip(q, 0.0, 1.0)
