"""Diversity-Only ablation of E²DT (paper, Sec. "Ablation Study"): remove quality (q_i constant)
and select purely by DT-latent diversity with the same greedy k-DPP on L = S + λI (q ≡ 1). The
pool, the signals (q is still computed, for the diagnostics columns), the refresh schedule and
the debiased mixed replay are E²DT's."""

from __future__ import annotations

import numpy as np

from methods.dt.sampling.e2dt_sampler import E2DTSampler


class DiversityOnlySampler(E2DTSampler):
    name = "diversity_only"

    def selection_quality(self, q: np.ndarray) -> np.ndarray:
        return np.ones_like(np.asarray(q, dtype=np.float64))
