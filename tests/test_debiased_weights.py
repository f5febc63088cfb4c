"""Debiased mixed replay (methods/selection/debiased_weights.py)."""

from __future__ import annotations

import numpy as np
import pytest

from methods.selection.debiased_weights import annealed_exponent, debiased_weights, effective_eta, expected_weight_share, mixed_batch_indices, n_from_selected, sample_debiased_batch

BUFFER = 60
SELECTED = np.array([3, 7, 11, 19, 23, 31, 37, 41, 47, 53, 57, 59])


def test_batch_is_stratified_with_floor_eta_b_from_the_selection() -> None:
    rng = np.random.default_rng(0)
    for eta, b, n_y in ((0.7, 32, 22), (0.29, 100, 29), (0.0, 16, 0), (0.7, 10, 7)):
        assert n_from_selected(b, eta, SELECTED.size) == n_y
        idx = mixed_batch_indices(rng, SELECTED, BUFFER, b, eta)
        assert idx.shape == (b,) and idx.dtype == np.int64
        assert np.all(np.isin(idx[:n_y], SELECTED))
        assert idx.min() >= 0 and idx.max() < BUFFER
    assert effective_eta(32, 0.7, SELECTED.size) == 22 / 32


def test_weights_follow_the_mixture_probability() -> None:
    idx = np.array([3, 7, 0, 1, 3, 2, 59, 58])  # in Y: 3, 7, 3, 59
    eta_eff = n_from_selected(len(idx), 0.5, SELECTED.size) / len(idx)
    p_in = eta_eff / SELECTED.size + (1 - eta_eff) / BUFFER
    p_out = (1 - eta_eff) / BUFFER
    raw = debiased_weights(idx, SELECTED, BUFFER, 0.5, self_normalise=False)
    in_y = np.isin(idx, SELECTED)
    np.testing.assert_allclose(raw[in_y], (1 / BUFFER) / p_in)
    np.testing.assert_allclose(raw[~in_y], (1 / BUFFER) / p_out)
    normalised = debiased_weights(idx, SELECTED, BUFFER, 0.5)
    assert normalised.mean() == pytest.approx(1.0)
    np.testing.assert_allclose(normalised, raw / raw.mean())
    # down-weighting of the over-sampled selection
    assert np.all(raw[in_y] < 1.0) and np.all(raw[~in_y] > 1.0)


def test_weighted_batch_mean_is_an_unbiased_estimate_of_the_buffer_mean() -> None:
    """Monte Carlo over 10k stratified batches: the raw-weighted mean (1/B) Σ ω_i f_i hits the
    buffer mean within 4 standard errors; the unweighted batch mean, and weights built from η
    instead of η_eff = ⌊ηB⌋/B, miss it by many standard errors."""
    rng = np.random.default_rng(123)
    in_y_buffer = np.isin(np.arange(BUFFER), SELECTED)
    f = 1.0 + 3.0 * in_y_buffer + 0.5 * rng.normal(size=BUFFER)  # Y holds the large values
    target = f.mean()
    b, eta, n_batches = 32, 0.7, 10_000
    batches = np.stack([mixed_batch_indices(rng, SELECTED, BUFFER, b, eta) for _ in range(n_batches)])
    # for a fixed B the weight of an index depends only on whether it is in Y
    probe = np.array([SELECTED[0]] + [0] * (b - 1))  # 0 is not in Y
    w_in, w_out = debiased_weights(probe, SELECTED, BUFFER, eta, self_normalise=False)[:2]
    np.testing.assert_allclose(debiased_weights(batches[0], SELECTED, BUFFER, eta, self_normalise=False), np.where(in_y_buffer[batches[0]], w_in, w_out))
    member = in_y_buffer[batches]

    def estimate(values: np.ndarray) -> tuple[float, float]:
        return float(values.mean()), float(values.std(ddof=1) / np.sqrt(n_batches))

    weighted, se = estimate(np.mean(np.where(member, w_in, w_out) * f[batches], axis=1))
    assert abs(weighted - target) < 4 * se
    plain, se_plain = estimate(np.mean(f[batches], axis=1))
    assert abs(plain - target) > 50 * se_plain  # the selection bias the weights remove
    w_in_eta, w_out_eta = debiased_weights(probe, SELECTED, BUFFER, eta, self_normalise=False, stratified=False)[:2]
    with_eta, se_eta = estimate(np.mean(np.where(member, w_in_eta, w_out_eta) * f[batches], axis=1))
    assert abs(with_eta - target) > 4 * se_eta  # η_eff, not η, makes the stratified batch unbiased


def test_empty_selection_means_uniform_replay() -> None:
    rng = np.random.default_rng(0)
    idx, w = sample_debiased_batch(rng, np.array([], dtype=np.int64), BUFFER, 16, 0.7)
    assert idx.shape == (16,)
    np.testing.assert_allclose(w, 1.0)


def test_bad_inputs_raise() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="distinct"):
        mixed_batch_indices(rng, np.array([1, 1, 2]), BUFFER, 8, 0.5)
    with pytest.raises(ValueError, match="buffer_size"):
        mixed_batch_indices(rng, np.array([1, 60]), BUFFER, 8, 0.5)
    with pytest.raises(ValueError, match="eta"):
        mixed_batch_indices(rng, SELECTED, BUFFER, 8, 1.2)
    with pytest.raises(ValueError, match="batch indices"):
        debiased_weights(np.array([0, 99]), SELECTED, BUFFER, 0.5)


def test_exponent_one_is_the_papers_weights_and_zero_is_all_ones() -> None:
    rng = np.random.default_rng(3)
    selected = np.array([2, 5, 7, 11])
    idx = mixed_batch_indices(rng, selected, 40, 10, 0.7)
    paper = debiased_weights(idx, selected, 40, 0.7, self_normalise=False)
    eta_eff = 7 / 10
    expected = (1 / 40) / (eta_eff * np.isin(idx, selected) / 4 + (1 - eta_eff) / 40)
    np.testing.assert_allclose(paper, expected)
    np.testing.assert_array_equal(debiased_weights(idx, selected, 40, 0.7, self_normalise=False, exponent=1.0), paper)
    np.testing.assert_array_equal(debiased_weights(idx, selected, 40, 0.7, exponent=0.0), np.ones(10))
    np.testing.assert_allclose(debiased_weights(idx, selected, 40, 0.7, self_normalise=False, exponent=0.5), np.sqrt(paper))
    with pytest.raises(ValueError, match="exponent must be in"):
        debiased_weights(idx, selected, 40, 0.7, exponent=1.5)


@pytest.mark.parametrize("exponent", [0.0, 0.5, 1.0])
def test_expected_weight_share_and_ess_match_monte_carlo(exponent: float) -> None:
    rng = np.random.default_rng(0)
    selected = np.arange(0, 400, 8)  # |Y| = 50 of |D| = 400
    shares, ess = [], []
    for _ in range(4000):
        idx = mixed_batch_indices(rng, selected, 400, 32, 0.7)
        w = debiased_weights(idx, selected, 400, 0.7, exponent=exponent)
        shares.append(w[np.isin(idx, selected)].sum() / w.sum())
        ess.append(w.sum() ** 2 / (w**2).sum())
    share, expected_ess = expected_weight_share(32, 0.7, 50, 400, exponent)
    assert share == pytest.approx(np.mean(shares), abs=0.01)
    assert expected_ess == pytest.approx(np.mean(ess), rel=0.05)
    if exponent == 0.0:
        assert expected_ess == 32.0
    if exponent == 1.0:  # the paper's weights: Y keeps about |Y|/|D| of the loss weight
        assert share == pytest.approx(50 / 400, abs=0.01)


def test_annealed_exponent_is_linear_and_clamped() -> None:
    assert [annealed_exponent(1.0, 0.4, p) for p in (-1.0, 0.0, 0.5, 1.0, 2.0)] == pytest.approx([0.4, 0.4, 0.7, 1.0, 1.0])
    assert annealed_exponent(0.3, None, 0.0) == 0.3
