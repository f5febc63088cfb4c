"""Diagnostics of a selected set (methods/selection/selection_diagnostics.py)."""

from __future__ import annotations

import numpy as np
import pytest

from methods.selection.selection_diagnostics import diversity, redundancy, stage_histogram, stage_histograms, summarise_selection


def test_diversity_is_one_for_far_apart_windows_and_small_for_duplicates() -> None:
    far = 100.0 * np.eye(6)
    assert diversity(far, sigma=1.0) == pytest.approx(1.0)
    duplicates = np.vstack([far, far[:1]])
    assert diversity(duplicates, sigma=1.0) < 0.1
    assert diversity(np.zeros((2, 3)), sigma=1.0) == pytest.approx(np.sqrt(2e-10), rel=1e-3)  # det [[1+ε, 1], [1, 1+ε]] ≈ 2ε
    # shrinking the spread lowers diversity monotonically
    rng = np.random.default_rng(0)
    base = rng.normal(size=(10, 4))
    values = [diversity(scale * base, sigma=1.0) for scale in (3.0, 1.0, 0.3, 0.1)]
    assert all(0.0 < v <= 1.0 for v in values)
    assert values == sorted(values, reverse=True)
    assert diversity(base[:1], sigma=1.0) == 1.0


def test_redundancy_counts_a_planted_near_duplicate_pair() -> None:
    far = 100.0 * np.eye(8)
    assert redundancy(far, sigma=1.0) == 0.0
    planted = np.vstack([far, far[3] + 0.01])  # S = exp(-1e-4) ≈ 1 with member 3
    assert redundancy(planted, sigma=1.0) == pytest.approx(2 / 9)
    loose = np.vstack([far, far[3] + np.eye(8)[0]])  # S = exp(-1) ≈ 0.37 < 0.9
    assert redundancy(loose, sigma=1.0) == 0.0
    assert redundancy(loose, sigma=1.0, threshold=0.3) == pytest.approx(2 / 9)


def test_stage_histograms_count_pool_and_selection() -> None:
    pool = np.array([0, 0, 0, 1, 1, 2, 3, 3])
    np.testing.assert_array_equal(stage_histogram(pool), [3, 2, 1, 2])
    np.testing.assert_array_equal(stage_histogram(pool, 6), [3, 2, 1, 2, 0, 0])
    hist = stage_histograms(pool, np.array([0, 5, 6]))
    np.testing.assert_array_equal(hist.selected_counts, [1, 0, 1, 1])
    np.testing.assert_allclose(hist.selected_fraction, [1 / 3, 0, 1 / 3, 1 / 3])
    assert hist.stages_covered == 3
    with pytest.raises(ValueError, match="out of range"):
        stage_histogram(pool, 2)


def test_summarise_selection_gives_one_flat_row() -> None:
    rng = np.random.default_rng(0)
    z, q = rng.normal(size=(20, 3)), rng.uniform(size=20)
    row = summarise_selection(z, q, np.array([1, 4, 9]), sigma=1.0, stage_labels=rng.integers(0, 3, size=20))
    assert row["k"] == 3 and 0 < row["diversity"] <= 1 and 0 <= row["redundancy"] <= 1
    assert row["mean_q_selected"] == pytest.approx(q[[1, 4, 9]].mean())
    assert sum(row[f"stage_{c}_selected_fraction"] for c in range(3)) == pytest.approx(1.0)
