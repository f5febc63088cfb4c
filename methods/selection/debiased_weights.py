"""Debiased mixed replay (paper, Sec. "Debiasing via Importance Sampling", Algorithm 1).

A batch of B windows mixes the k-DPP selection Y with the whole buffer D = {0, …, |D|−1}:

    B_Y ~ Unif(Y), |B_Y| = ⌊ηB⌋,   B_D ~ Unif(D), |B_D| = B − ⌊ηB⌋   (both with replacement),

and every drawn index i gets the importance weight

    p_i = η·1{i ∈ Y}/|Y| + (1 − η)/|D|,   ω_i = (1/|D|) / p_i,

where p_i is the per-draw mixture probability ("with probability η a uniform draw from Y,
otherwise a uniform draw from D") and 1/|D| the target (uniform-over-buffer) probability.

Choices made here (the paper writes η throughout):

* The batch is *stratified*: exactly ⌊ηB⌋ draws from Y (as in Algorithm 1), not a Bernoulli
  number. The weights then use η_eff = ⌊ηB⌋/B in place of η. With η_eff the estimator
  (1/B) Σ_{i∈batch} ω_i f_i is *exactly* unbiased for the buffer mean (1/|D|) Σ_{i∈D} f_i:
      E = η_eff·(1/|Y|)Σ_{i∈Y} ω_i f_i + (1−η_eff)·(1/|D|)Σ_{i∈D} ω_i f_i = Σ_i p_i ω_i f_i = (1/|D|)Σ_i f_i.
  (With η ≠ η_eff it would be off by a term of order |η − η_eff|.) Pass `stratified=False`
  to use η itself, which is exact for a Bernoulli(η) per-draw mixture.
* Self-normalisation (default): ω_i / mean_batch(ω), so that the weights average 1 over the
  batch and the weighted loss keeps the scale of uniform replay (learning rates tuned for
  uniform replay still apply). This trades exact unbiasedness for lower variance (it is
  consistent, not unbiased); `self_normalise=False` gives the raw ω_i.
* An exponent β (`is_exponent`, PER's β; Schaul et al. 2016) tempers the correction: the weights
  are ω_i^β, self-normalised as above. β = 1 is the paper's Algorithm 1; β = 0 gives every
  window weight 1 (the mixed batch as drawn, biased towards Y). With the paper's weights Y's
  share of the batch's loss weight is only about |Y|/|D| (the correction undoes the selection)
  and the effective batch is ≈ (1 − η)B; `expected_weight_share` gives both for any β.
* An empty Y (before the first refresh) means a plain uniform batch from D, all weights 1.
* Unbiasedness needs support everywhere: with η = 1 the items outside Y are never drawn.

Indices are *buffer* window indices (0 ≤ i < |D|), not positions in the candidate pool: map
a `KDPPSelection` through the pool's buffer ids first (`pool_ids[selection.indices]`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["n_from_selected", "effective_eta", "mixed_batch_indices", "debiased_weights", "sample_debiased_batch", "expected_weight_share", "annealed_exponent"]


def _check_eta(eta: float) -> float:
    eta = float(eta)
    if not (math.isfinite(eta) and 0.0 <= eta <= 1.0):
        raise ValueError(f"eta must be in [0, 1], got {eta!r}")
    return eta


def _check_selected(selected: ArrayLike, buffer_size: int) -> np.ndarray:
    if not (isinstance(buffer_size, int | np.integer) and buffer_size >= 1):
        raise ValueError(f"buffer_size must be an integer >= 1, got {buffer_size!r}")
    y = np.asarray(selected, dtype=np.int64).reshape(-1)
    if y.size and (y.min() < 0 or y.max() >= buffer_size):
        raise ValueError(f"selected indices must lie in [0, buffer_size={buffer_size}), got range [{y.min()}, {y.max()}]")
    if np.unique(y).size != y.size:
        raise ValueError(f"selected indices must be distinct, got {y.size - np.unique(y).size} duplicates")
    return y


def n_from_selected(batch_size: int, eta: float, n_selected: int) -> int:
    """|B_Y| = ⌊ηB⌋ (0 when Y is empty). A 1e-9 slack keeps e.g. ⌊0.29·100⌋ = 29 despite rounding."""
    if not (isinstance(batch_size, int | np.integer) and batch_size >= 1):
        raise ValueError(f"batch_size must be an integer >= 1, got {batch_size!r}")
    eta = _check_eta(eta)
    if n_selected == 0:
        return 0
    return min(int(batch_size), int(math.floor(eta * batch_size + 1e-9)))


def effective_eta(batch_size: int, eta: float, n_selected: int) -> float:
    """η_eff = ⌊ηB⌋/B: the fraction of a stratified batch that comes from Y."""
    return n_from_selected(batch_size, eta, n_selected) / int(batch_size)


def mixed_batch_indices(rng: np.random.Generator, selected: ArrayLike, buffer_size: int, batch_size: int, eta: float) -> np.ndarray:
    """A stratified mixed batch: ⌊ηB⌋ uniform draws from Y, then B − ⌊ηB⌋ from D (with replacement).

    Returns int64 [B], the Y draws first. Y = `selected` (distinct buffer indices).
    """
    y = _check_selected(selected, buffer_size)
    n_y = n_from_selected(batch_size, eta, y.size)
    from_y = y[rng.integers(0, y.size, size=n_y)] if n_y else np.zeros(0, dtype=np.int64)
    from_d = rng.integers(0, buffer_size, size=int(batch_size) - n_y, dtype=np.int64)
    return np.concatenate([from_y, from_d]).astype(np.int64)


def debiased_weights(indices: ArrayLike, selected: ArrayLike, buffer_size: int, eta: float, self_normalise: bool = True, *, stratified: bool = True, exponent: float = 1.0) -> np.ndarray:
    """Importance weights ω_i^β, ω_i = (1/|D|)/p_i, for a batch from `mixed_batch_indices` (float64 [B]).

    p_i = η'·1{i∈Y}/|Y| + (1−η')/|D| with η' = η_eff = ⌊ηB⌋/B (B = len(indices)) when
    `stratified`, else η' = η. β = `exponent` (1: the paper's weights, 0: all ones).
    `self_normalise` divides by the batch mean so the weights average 1 (see the module
    docstring for these choices).
    """
    exponent = _check_exponent(exponent)
    idx = np.asarray(indices, dtype=np.int64).reshape(-1)
    y = _check_selected(selected, buffer_size)
    if idx.size == 0:
        return np.zeros(0)
    if idx.min() < 0 or idx.max() >= buffer_size:
        raise ValueError(f"batch indices must lie in [0, buffer_size={buffer_size}), got range [{idx.min()}, {idx.max()}]")
    eta_used = effective_eta(idx.size, eta, y.size) if stratified else (_check_eta(eta) if y.size else 0.0)
    in_y = np.isin(idx, y)
    p = (1.0 - eta_used) / buffer_size + (eta_used / y.size if y.size else 0.0) * in_y
    if np.any(p <= 0.0):
        raise ValueError("a batch index has zero probability under the mixture (eta = 1 and an index outside the selection)")
    w = (1.0 / buffer_size) / p
    if exponent != 1.0:
        w = w**exponent
    return w / w.mean() if self_normalise else w


def _check_exponent(exponent: float) -> float:
    exponent = float(exponent)
    if not (math.isfinite(exponent) and 0.0 <= exponent <= 1.0):
        raise ValueError(f"the importance-weight exponent must be in [0, 1], got {exponent!r}")
    return exponent


def expected_weight_share(batch_size: int, eta: float, n_selected: int, buffer_size: int, exponent: float = 1.0) -> tuple[float, float]:
    """(Y's share of the batch's loss weight, the batch's effective sample size (Σω)²/Σω²) for a
    stratified mixed batch with weights ω^β, in expectation over the draws (the ⌊ηB⌋ draws from Y
    plus the draws from D that land in Y, each weighted ω_Y^β; the rest ω_D^β). Both are
    invariant to self-normalisation. An empty Y gives (0, B)."""
    exponent = _check_exponent(exponent)
    n_y = n_from_selected(batch_size, eta, n_selected)
    if n_y == 0:
        return 0.0, float(batch_size)
    eta_eff = n_y / batch_size
    in_y = n_y + (batch_size - n_y) * n_selected / buffer_size
    outside = batch_size - in_y
    w_y = ((1.0 / buffer_size) / (eta_eff / n_selected + (1.0 - eta_eff) / buffer_size)) ** exponent
    w_d = (1.0 / (1.0 - eta_eff)) ** exponent if eta_eff < 1.0 else 0.0
    total = in_y * w_y + outside * w_d
    return float(in_y * w_y / total), float(total**2 / (in_y * w_y**2 + outside * w_d**2))


def annealed_exponent(final: float, start: float | None, progress: float) -> float:
    """β at `progress` ∈ [0, 1] of training: linear from `start` to `final` (PER's schedule), or
    `final` throughout when `start` is None."""
    if start is None:
        return float(final)
    return float(start) + (float(final) - float(start)) * min(max(float(progress), 0.0), 1.0)


def sample_debiased_batch(rng: np.random.Generator, selected: ArrayLike, buffer_size: int, batch_size: int, eta: float, self_normalise: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(indices, weights): `mixed_batch_indices` and their `debiased_weights`, in one call."""
    idx = mixed_batch_indices(rng, selected, buffer_size, batch_size, eta)
    return idx, debiased_weights(idx, selected, buffer_size, eta, self_normalise)
