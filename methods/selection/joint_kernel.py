"""The quality–diversity joint kernel of E²DT, on small index sets.

    S_ij = exp(-||z_i - z_j||² / σ²)            (RBF similarity on DT embeddings z ∈ R^{N×d})
    L    = Q^½ S Q^½ + λI,  Q = diag(q)          (L_ij = √q_i · S_ij · √q_j + λ·1{i=j})

This module builds S or L only for a *given* set of rows and columns (|Y|×|Y| for
diagnostics and tests, or a row block); the k-DPP sampler in `kdpp_greedy` never
materialises the N×N kernel. σ comes from `median_bandwidth`: σ is the median pairwise
Euclidean distance, so the σ² that divides in S is the *squared* median distance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["median_bandwidth", "rbf_similarity", "joint_kernel_submatrix", "as_rng"]


def as_rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    """A numpy Generator from a Generator, a seed, or None (None means the fixed seed 0: deterministic)."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else rng)


def _as_embeddings(z: ArrayLike, name: str = "z") -> np.ndarray:
    arr = np.asarray(z, dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array [N, d] of embeddings, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _check_sigma(sigma: float) -> float:
    sigma = float(sigma)
    if not np.isfinite(sigma) or sigma <= 0.0:
        raise ValueError(f"sigma must be a finite positive bandwidth, got {sigma!r}")
    return sigma


def rbf_similarity(z_a: ArrayLike, z_b: ArrayLike | None, sigma: float) -> np.ndarray:
    """S[a, b] = exp(-||z_a - z_b||² / σ²) in float64, shape [len(z_a), len(z_b)].

    Squared distances use ||a||² + ||b||² - 2 a·b, clamped at 0 against rounding. With
    `z_b=None` the result is the symmetric S of `z_a` with an exact unit diagonal.
    """
    sigma = _check_sigma(sigma)
    a = _as_embeddings(z_a, "z_a")
    b = a if z_b is None else _as_embeddings(z_b, "z_b")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"z_a and z_b must have the same embedding dimension, got {a.shape[1]} and {b.shape[1]}")
    sq_dist = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * (a @ b.T)
    np.maximum(sq_dist, 0.0, out=sq_dist)
    s = np.exp(-sq_dist / (sigma * sigma))
    if z_b is None:
        s = 0.5 * (s + s.T)
        np.fill_diagonal(s, 1.0)
    return s


def joint_kernel_submatrix(z: ArrayLike, q: ArrayLike, indices: ArrayLike, sigma: float, lam: float) -> np.ndarray:
    """L_Y = Q_Y^½ S_Y Q_Y^½ + λI for the index set Y = `indices` (float64, |Y|×|Y|)."""
    z_all = _as_embeddings(z)
    q_all = np.asarray(q, dtype=np.float64)
    idx = np.asarray(indices, dtype=np.int64)
    if q_all.shape != (z_all.shape[0],):
        raise ValueError(f"q must have shape ({z_all.shape[0]},) to match z, got {q_all.shape}")
    if np.any(q_all < 0):
        raise ValueError(f"q must be non-negative, got min {q_all.min()!r}")
    sqrt_q = np.sqrt(q_all[idx])
    s = rbf_similarity(z_all[idx], None, sigma)
    return sqrt_q[:, None] * s * sqrt_q[None, :] + float(lam) * np.eye(len(idx))


def median_bandwidth(z: ArrayLike, max_points: int = 2000, rng: np.random.Generator | int | None = None) -> float:
    """σ for the RBF kernel: the median of the pairwise Euclidean distances ||z_i - z_j||, i < j.

    When N > `max_points` the median is estimated on a uniform random subsample of
    `max_points` rows drawn without replacement with `rng` (None = seed 0, deterministic),
    which costs O(max_points² d) instead of O(N² d). The kernel then divides by σ², i.e. by
    the squared median distance. Degenerate pools: if the median distance is 0 (more than
    half the pairs are duplicates) the median of the non-zero distances is used; if all
    points coincide, 1.0 is returned (every σ gives S = 1 then).
    """
    arr = _as_embeddings(z)
    n = arr.shape[0]
    if n < 2:
        raise ValueError(f"median_bandwidth needs at least 2 embeddings, got {n}")
    if max_points < 2:
        raise ValueError(f"max_points must be >= 2, got {max_points}")
    if n > max_points:
        arr = arr[np.sort(as_rng(rng).choice(n, size=max_points, replace=False))]
    sq = (arr * arr).sum(1)
    sq_dist = sq[:, None] + sq[None, :] - 2.0 * (arr @ arr.T)
    iu = np.triu_indices(arr.shape[0], k=1)
    dist = np.sqrt(np.maximum(sq_dist[iu], 0.0))
    med = float(np.median(dist))
    if med > 0.0:
        return med
    nonzero = dist[dist > 0.0]
    return float(np.median(nonzero)) if nonzero.size else 1.0
