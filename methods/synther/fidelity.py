"""SynthER's fidelity checks of synthetic transitions against real ones (numpy only).

- marginal fit: the mean over dimensions of the 1-D Wasserstein-1 distance between synthetic and
  real samples, both z-scored with the real data's statistics (equal-size samples: W1 is the mean
  absolute difference of the sorted values).
- dynamics error: for each synthetic (s, a), the real transition whose z-scored (s, a) is
  nearest; the error is the mean squared difference of the z-scored s' (the simulator cannot be
  reset to a synthetic state through the task contract, see methods/README.md). The same error
  of held-out real transitions against the rest of the real data is the floor it is read against.
"""

from __future__ import annotations

import numpy as np


def mean_wasserstein1(synthetic: np.ndarray, real: np.ndarray, rng: np.random.Generator, n: int = 2000) -> float:
    n = min(n, len(synthetic), len(real))
    mean, std = real.mean(axis=0), real.std(axis=0)
    std = np.where(std < 1e-6, 1.0, std)
    a = np.sort((synthetic[rng.choice(len(synthetic), n, replace=False)] - mean) / std, axis=0)
    b = np.sort((real[rng.choice(len(real), n, replace=False)] - mean) / std, axis=0)
    return float(np.abs(a - b).mean())


def nearest_neighbour_dynamics_error(query_sa: np.ndarray, query_next: np.ndarray, ref_sa: np.ndarray, ref_next: np.ndarray, chunk: int = 512) -> float:
    """Mean over queries of ||s'_query - s'_nn||² / obs_dim, nn = the nearest reference (s, a); z-scored inputs."""
    errors = []
    ref_sq = (ref_sa**2).sum(axis=1)
    for start in range(0, len(query_sa), chunk):
        q = query_sa[start : start + chunk]
        dist = (q**2).sum(axis=1)[:, None] - 2.0 * q @ ref_sa.T + ref_sq[None]
        nn = dist.argmin(axis=1)
        errors.append(((query_next[start : start + chunk] - ref_next[nn]) ** 2).mean(axis=1))
    return float(np.concatenate(errors).mean())


def fidelity(synthetic: np.ndarray, real: np.ndarray, obs_dim: int, act_dim: int, rng: np.random.Generator, queries: int = 1000) -> dict[str, float]:
    """w1 (marginal fit), dyn_err (synthetic vs real nearest neighbour) and dyn_err_real (held-out
    real vs the rest of the real data), on flat [s, a, r, s', done] rows."""
    mean, std = real.mean(axis=0), real.std(axis=0)
    std = np.where(std < 1e-6, 1.0, std)
    z_real, z_syn = (real - mean) / std, (synthetic - mean) / std
    sa, nxt = slice(0, obs_dim + act_dim), slice(obs_dim + act_dim + 1, obs_dim + act_dim + 1 + obs_dim)
    order = rng.permutation(len(real))
    held = order[: min(queries, len(real) // 5)]
    rest = order[len(held) :]
    syn = z_syn[rng.choice(len(synthetic), min(queries, len(synthetic)), replace=False)]
    ref_sa, ref_next = z_real[rest, sa], z_real[rest, nxt]
    return {
        "w1": mean_wasserstein1(synthetic, real, rng),
        "dyn_err": nearest_neighbour_dynamics_error(syn[:, sa], syn[:, nxt], ref_sa, ref_next),
        "dyn_err_real": nearest_neighbour_dynamics_error(z_real[held, sa], z_real[held, nxt], ref_sa, ref_next) if len(held) else float("nan"),
    }
