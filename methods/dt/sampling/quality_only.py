"""Quality-Only ablation of E²DT (paper, Sec. "Ablation Study"): remove diversity (no k-DPP) and
greedily select the k windows with the highest q(w); ties go to the lower pool position. The pool,
the signals, q itself, the refresh schedule and the debiased mixed replay are E²DT's."""

from __future__ import annotations

import numpy as np

from methods.dt.sampling.e2dt_sampler import E2DTSampler


def top_k_by_quality(q: np.ndarray, k: int) -> np.ndarray:
    """Pool positions of the k largest q (stable: equal q keeps pool order)."""
    return np.argsort(-np.asarray(q, dtype=np.float64), kind="stable")[:k].astype(np.int64)


class QualityOnlySampler(E2DTSampler):
    name = "quality_only"

    def select(self, z: np.ndarray, q: np.ndarray, k: int, sigma: float) -> np.ndarray:
        return top_k_by_quality(self.selection_quality(q), k)
