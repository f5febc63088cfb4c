"""Diagnostics of a selected set Y (for `selection.csv`): diversity, redundancy, stage coverage.

All on |Y|×|Y| matrices in float64 (|Y| = k is at most a few thousand), with the RBF
similarity S_ij = exp(-||z_i - z_j||²/σ²) of the sampler (`joint_kernel.rbf_similarity`).

* diversity(Y)  = det(S_Y)^{1/|Y|} = exp(log det S_Y / |Y|) ∈ (0, 1]: 1 when the windows are
  mutually far apart (S_Y = I), → 0 as members approach duplicates (Hadamard: det S_Y ≤ 1).
* redundancy(Y) = fraction of members with another member at S_ij ≥ threshold.
* stage histograms of the pool and of Y, to see whether rare stages are covered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from methods.selection.joint_kernel import rbf_similarity

__all__ = ["DIVERSITY_JITTER", "diversity", "redundancy", "stage_histogram", "StageHistograms", "stage_histograms", "summarise_selection"]

DIVERSITY_JITTER = 1e-10
"""Added to the diagonal of S_Y before slogdet so exact duplicates give a tiny positive det, not -inf."""


def _selected_embeddings(z_y: ArrayLike) -> np.ndarray:
    z = np.asarray(z_y, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"z_y must be a 2-D array [|Y|, d], got shape {z.shape}")
    return z


def diversity(z_y: ArrayLike, sigma: float) -> float:
    """exp(log det(S_Y + εI) / |Y|) with ε = DIVERSITY_JITTER, clipped to (0, 1]; 1.0 for |Y| ≤ 1.

    Exact duplicates in Y give about ε^{1/|Y|} per duplicated pair (e.g. 1e-5 for two
    identical windows), far apart windows give 1.
    """
    z = _selected_embeddings(z_y)
    n = z.shape[0]
    if n <= 1:
        return 1.0
    s = rbf_similarity(z, None, sigma) + DIVERSITY_JITTER * np.eye(n)
    sign, logdet = np.linalg.slogdet(s)
    if sign <= 0:
        return float(DIVERSITY_JITTER)
    return float(min(1.0, np.exp(logdet / n)))


def redundancy(z_y: ArrayLike, sigma: float, threshold: float = 0.9) -> float:
    """Fraction of Y that has at least one *other* member j with S_ij ≥ `threshold` (0.0 for |Y| ≤ 1)."""
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold!r}")
    z = _selected_embeddings(z_y)
    n = z.shape[0]
    if n <= 1:
        return 0.0
    s = rbf_similarity(z, None, sigma)
    np.fill_diagonal(s, -np.inf)
    return float(np.mean(s.max(axis=1) >= threshold))


def stage_histogram(labels: ArrayLike, n_stages: int | None = None) -> np.ndarray:
    """Counts per stage 0..n_stages−1 (int64); n_stages defaults to max label + 1."""
    lab = np.asarray(labels, dtype=np.int64).reshape(-1)
    if lab.size and lab.min() < 0:
        raise ValueError(f"stage labels must be >= 0, got {lab.min()}")
    size = int(lab.max()) + 1 if (n_stages is None and lab.size) else int(n_stages or 0)
    if lab.size and lab.max() >= size:
        raise ValueError(f"stage label {lab.max()} is out of range for n_stages={size}")
    return np.bincount(lab, minlength=size).astype(np.int64)


@dataclass(frozen=True)
class StageHistograms:
    """Stage counts and fractions in the candidate pool and in the selection."""

    pool_counts: np.ndarray
    selected_counts: np.ndarray

    @property
    def pool_fraction(self) -> np.ndarray:
        return self.pool_counts / max(1, int(self.pool_counts.sum()))

    @property
    def selected_fraction(self) -> np.ndarray:
        return self.selected_counts / max(1, int(self.selected_counts.sum()))

    @property
    def stages_covered(self) -> int:
        """Number of stages present in the pool that the selection also contains."""
        return int(np.sum((self.pool_counts > 0) & (self.selected_counts > 0)))


def stage_histograms(pool_labels: ArrayLike, selected: ArrayLike, n_stages: int | None = None) -> StageHistograms:
    """Histograms of stage labels over the pool and over Y (`selected`: pool positions)."""
    pool = np.asarray(pool_labels, dtype=np.int64).reshape(-1)
    size = n_stages if n_stages is not None else (int(pool.max()) + 1 if pool.size else 0)
    sel = pool[np.asarray(selected, dtype=np.int64)]
    return StageHistograms(stage_histogram(pool, size), stage_histogram(sel, size))


def summarise_selection(z: ArrayLike, q: ArrayLike, selected: ArrayLike, sigma: float, stage_labels: ArrayLike | None = None, redundancy_threshold: float = 0.9) -> dict[str, float]:
    """One flat row for selection.csv: k, diversity, redundancy, mean q (pool, selection), stage coverage.

    `selected` are pool positions (e.g. `KDPPSelection.indices`); z, q, stage_labels index the pool.
    """
    z_all = np.asarray(z, dtype=np.float64)
    q_all = np.asarray(q, dtype=np.float64)
    sel = np.asarray(selected, dtype=np.int64)
    row: dict[str, float] = {
        "k": float(sel.size),
        "diversity": diversity(z_all[sel], sigma),
        "redundancy": redundancy(z_all[sel], sigma, redundancy_threshold),
        "mean_q_pool": float(q_all.mean()) if q_all.size else float("nan"),
        "mean_q_selected": float(q_all[sel].mean()) if sel.size else float("nan"),
    }
    if stage_labels is not None:
        hist = stage_histograms(stage_labels, sel)
        row["stages_in_pool"] = float(np.sum(hist.pool_counts > 0))
        row["stages_covered"] = float(hist.stages_covered)
        for c, frac in enumerate(hist.selected_fraction):
            row[f"stage_{c}_selected_fraction"] = float(frac)
        for c, frac in enumerate(hist.pool_fraction):
            row[f"stage_{c}_pool_fraction"] = float(frac)
    return row
