"""Quality components of E²DT (methods/selection/quality.py): ranges, monotonicity, formulas."""

from __future__ import annotations

import numpy as np
import pytest

from methods.selection.quality import (
    check_quality_weights,
    composite_quality,
    discounted_window_return,
    kmeans_stage_labels,
    normalised_uncertainty,
    rtg_quantile,
    stage_rarity,
    trace_of_covariance,
)


def test_discounted_window_return_matches_the_sum_and_honours_the_mask() -> None:
    rewards = np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(discounted_window_return(rewards, 0.5), [1 + 1.0 + 0.75, 0.25])
    np.testing.assert_allclose(discounted_window_return(rewards, 1.0), [6.0, 1.0])
    mask = np.array([[True, True, False], [True, True, True]])
    np.testing.assert_allclose(discounted_window_return(rewards, 0.5, mask), [2.0, 0.25])
    with pytest.raises(ValueError, match="gamma"):
        discounted_window_return(rewards, 1.5)


def test_rtg_quantile_is_a_monotone_map_onto_zero_one() -> None:
    rng = np.random.default_rng(0)
    g = np.concatenate([rng.normal(size=200), [1e6, -1e6], np.full(5, 0.3)])  # outliers and ties
    rq = rtg_quantile(g)
    assert rq.min() == 0.0 and rq.max() == 1.0
    order = np.argsort(g, kind="stable")
    assert np.all(np.diff(rq[order]) >= 0)  # non-decreasing in G
    assert np.all(np.diff(rq[order])[np.diff(g[order]) > 0] > 0)  # strictly where G increases
    tied = rq[g == 0.3]
    assert np.all(tied == tied[0])
    # ranks only: a monotone transform (scale, shift, outlier size) changes nothing
    np.testing.assert_array_equal(rtg_quantile(3.0 * g - 7.0), rq)
    np.testing.assert_allclose(rtg_quantile([10.0, 20.0, 20.0, 30.0]), [0.0, 0.5, 0.5, 1.0])
    np.testing.assert_allclose(rtg_quantile([4.0, 4.0, 4.0]), [0.5, 0.5, 0.5])


def test_trace_of_covariance_is_the_trace_of_the_unbiased_covariance() -> None:
    rng = np.random.default_rng(1)
    m, n, h, a = 6, 5, 4, 3
    means = rng.normal(size=(m, n, h, a)) * rng.uniform(0.1, 2.0, size=(1, n, 1, 1))
    u = trace_of_covariance(means)
    for w in range(n):
        flat = means[:, w].reshape(m, -1)
        assert u[w] == pytest.approx(np.trace(np.cov(flat, rowvar=False)))  # np.cov: ddof = 1
    mask = np.ones((n, h), dtype=bool)
    mask[0, 2:] = False
    u_masked = trace_of_covariance(means, mask)
    assert u_masked[0] == pytest.approx(np.trace(np.cov(means[:, 0, :2].reshape(m, -1), rowvar=False)))
    np.testing.assert_allclose(u_masked[1:], u[1:])
    np.testing.assert_allclose(trace_of_covariance(np.repeat(means[:1], 3, axis=0)), 0.0, atol=1e-20)  # identical passes
    with pytest.raises(ValueError, match="M >= 2"):
        trace_of_covariance(means[:1])


def test_normalised_uncertainty_is_min_max_with_a_constant_fallback() -> None:
    u = np.array([2.0, 4.0, 3.0, 10.0])
    np.testing.assert_allclose(normalised_uncertainty(u), [0.0, 0.25, 0.125, 1.0])
    np.testing.assert_array_equal(normalised_uncertainty(np.full(4, 7.0)), np.zeros(4))


def test_stage_rarity_is_in_zero_one_and_decreasing_in_frequency() -> None:
    labels = np.array([0] * 50 + [1] * 20 + [2] * 5 + [3] * 1)
    for alpha in (0.0, 1.0, 5.0):
        rho = stage_rarity(labels, alpha)
        assert rho.min() >= 0.0 and rho.max() <= 1.0
        per_stage = [rho[labels == c][0] for c in range(4)]  # counts 50 > 20 > 5 > 1
        assert per_stage[0] == 0.0
        assert per_stage[0] < per_stage[1] < per_stage[2] < per_stage[3]
        for c in range(4):
            assert np.all(rho[labels == c] == per_stage[c])
    assert stage_rarity(labels, 0.0)[-1] == pytest.approx(1 - 1 / 50)
    assert stage_rarity(labels, 1.0)[-1] == pytest.approx(1 - 2 / 51)  # add-α damps one-off stages
    np.testing.assert_array_equal(stage_rarity(np.full(7, 3)), np.zeros(7))
    with pytest.raises(ValueError, match="smoothing_alpha"):
        stage_rarity(labels, -1.0)


def test_kmeans_stage_labels_recovers_separated_blobs_deterministically() -> None:
    rng = np.random.default_rng(2)
    centers = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    truth = rng.integers(0, 3, size=300)
    z = centers[truth] + 0.3 * rng.normal(size=(300, 2))
    labels = kmeans_stage_labels(z, 3, rng=0)
    assert labels[0] == 0 and set(labels.tolist()) == {0, 1, 2}
    for c in range(3):  # each found cluster is one true blob
        assert len(set(truth[labels == c].tolist())) == 1
    np.testing.assert_array_equal(labels, kmeans_stage_labels(z, 3, rng=0))
    assert set(kmeans_stage_labels(z[:2], 5, rng=0).tolist()) <= {0, 1}  # K capped at distinct rows


def test_composite_quality_checks_weights_and_components() -> None:
    rq, unc, rho = np.array([0.0, 0.5, 1.0]), np.array([1.0, 0.0, 0.5]), np.array([0.2, 0.4, 0.0])
    q = composite_quality(rq, unc, rho, 0.5, 0.25, 0.25)
    np.testing.assert_allclose(q, 0.5 * rq + 0.25 * unc + 0.25 * rho)
    assert q.min() >= 0.0 and q.max() <= 1.0
    composite_quality(rq, unc, rho, 0.5, 0.25, 0.25 + 5e-7)  # within tolerance
    with pytest.raises(ValueError, match=r"alpha=0\.5.*beta=0\.3.*zeta=0\.3"):
        composite_quality(rq, unc, rho, 0.5, 0.3, 0.3)
    with pytest.raises(ValueError, match="sum to 1"):
        check_quality_weights(0.2, 0.2, 0.2)
    with pytest.raises(ValueError, match=">= 0"):
        check_quality_weights(1.5, -0.25, -0.25)
    with pytest.raises(ValueError, match="unc must lie in"):
        composite_quality(rq, unc * 2, rho, 0.5, 0.25, 0.25)
    with pytest.raises(ValueError, match="one shape"):
        composite_quality(rq, unc[:2], rho, 0.5, 0.25, 0.25)
