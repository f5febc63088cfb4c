"""Greedy MAP k-DPP (methods/selection/kdpp_greedy.py) against direct linear algebra."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch

from methods.selection.joint_kernel import joint_kernel_submatrix, median_bandwidth, rbf_similarity
from methods.selection.kdpp_greedy import KDPPSelection, greedy_kdpp_map, greedy_kdpp_map_naive

LAM = 1e-3


def small_problem(seed: int, n: int = 8, d: int = 4) -> tuple[np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((n, d))
    q = rng.uniform(0.0, 1.0, n)
    return z, q, median_bandwidth(z)


def log_det(z: np.ndarray, q: np.ndarray, subset: list[int] | np.ndarray, sigma: float, lam: float) -> float:
    if len(subset) == 0:
        return 0.0
    sign, value = np.linalg.slogdet(joint_kernel_submatrix(z, q, np.asarray(subset), sigma, lam))
    assert sign > 0
    return float(value)


def full_kernel(z: np.ndarray, q: np.ndarray, sigma: float, lam: float) -> np.ndarray:
    sq = np.sqrt(q)
    return sq[:, None] * rbf_similarity(z, None, sigma) * sq[None, :] + lam * np.eye(len(q))


SOLVERS = {
    "naive": lambda z, q, k, s, lam: greedy_kdpp_map_naive(z, q, k, s, lam),
    "fast32": lambda z, q, k, s, lam: greedy_kdpp_map(z, q, k, s, lam),
    "fast64": lambda z, q, k, s, lam: greedy_kdpp_map(z, q, k, s, lam, dtype=torch.float64),
    "fast64_tiny_blocks": lambda z, q, k, s, lam: greedy_kdpp_map(z, q, k, s, lam, dtype=torch.float64, flush_every=2, candidate_block=1, shortlist=3),
}
GAIN_RTOL = {"naive": 1e-9, "fast32": 1e-4, "fast64": 1e-9, "fast64_tiny_blocks": 1e-9}


@pytest.mark.parametrize("solver", sorted(SOLVERS))
@pytest.mark.parametrize("seed", range(6))
def test_each_step_picks_the_argmax_of_the_direct_log_det_increment(solver: str, seed: int) -> None:
    z, q, sigma = small_problem(seed)
    sel = SOLVERS[solver](z, q, 3, sigma, LAM)
    assert isinstance(sel, KDPPSelection) and len(sel) == 3
    chosen: list[int] = []
    for j in sel.indices:
        base = log_det(z, q, chosen, sigma, LAM)
        increments = {i: log_det(z, q, chosen + [i], sigma, LAM) - base for i in range(len(q)) if i not in chosen}
        assert int(j) == max(increments, key=increments.__getitem__)
        chosen.append(int(j))


@pytest.mark.parametrize("solver", sorted(SOLVERS))
@pytest.mark.parametrize("seed", range(4))
def test_gains_are_log_schur_complements_and_sum_to_log_det(solver: str, seed: int) -> None:
    z, q, sigma = small_problem(seed, n=40, d=6)
    k = 12
    sel = SOLVERS[solver](z, q, k, sigma, LAM)
    L = full_kernel(z, q, sigma, LAM)
    for t, j in enumerate(sel.indices):
        y = sel.indices[:t]
        schur = L[j, j] - (L[j, y] @ np.linalg.solve(L[np.ix_(y, y)], L[y, j]) if t else 0.0)
        np.testing.assert_allclose(sel.gains[t], np.log(schur), rtol=GAIN_RTOL[solver], atol=GAIN_RTOL[solver])
    np.testing.assert_allclose(sel.log_det, log_det(z, q, sel.indices, sigma, LAM), rtol=GAIN_RTOL[solver] * 10)
    np.testing.assert_allclose(sel.log_det, sel.gains.sum())


def test_greedy_against_brute_force_on_small_pools() -> None:
    """What is true of greedy MAP: never above the optimum, above (almost) every random subset,
    and optimal on most small instances (not all: greedy is an approximation)."""
    n, k, optimal = 8, 3, 0
    for seed in range(30):
        z, q, sigma = small_problem(seed, n=n)
        sel = greedy_kdpp_map_naive(z, q, k, sigma, LAM)
        L = full_kernel(z, q, sigma, LAM)

        def subset_log_det(c: np.ndarray | tuple[int, ...], L: np.ndarray = L) -> float:
            return float(np.linalg.slogdet(L[np.ix_(c, c)])[1])

        assert sel.log_det == pytest.approx(subset_log_det(tuple(sel.indices)), abs=1e-9)
        best = max(subset_log_det(c) for c in itertools.combinations(range(n), k))
        assert sel.log_det <= best + 1e-9
        optimal += abs(sel.log_det - best) < 1e-9
        rng = np.random.default_rng(1000 + seed)
        random_values = np.array([subset_log_det(rng.choice(n, k, replace=False)) for _ in range(200)])
        assert np.mean(random_values > sel.log_det + 1e-12) <= 0.05
    assert optimal >= 24  # 27 of these 30 instances


@pytest.mark.parametrize("seed", range(4))
def test_fast_path_selects_the_same_items_as_the_naive_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, d, k = 300, 16, 30
    z = rng.standard_normal((n, d)).astype(np.float32)
    q = rng.uniform(0.0, 1.0, n)
    sigma = median_bandwidth(z)
    ref = greedy_kdpp_map_naive(z, q, k, sigma, LAM)
    for kwargs in ({}, {"flush_every": 3, "candidate_block": 2, "shortlist": 8}, {"flush_every": 1}):
        fast = greedy_kdpp_map(z, q, k, sigma, LAM, **kwargs)
        np.testing.assert_array_equal(fast.indices, ref.indices)
        np.testing.assert_allclose(fast.gains, ref.gains, rtol=1e-4, atol=1e-5)
        fast64 = greedy_kdpp_map(z, q, k, sigma, LAM, dtype=torch.float64, **kwargs)
        np.testing.assert_array_equal(fast64.indices, ref.indices)
        np.testing.assert_allclose(fast64.gains, ref.gains, rtol=1e-10)


def test_fast_path_accepts_torch_tensors_and_is_deterministic() -> None:
    rng = np.random.default_rng(7)
    z = rng.standard_normal((500, 8))
    q = rng.uniform(0.0, 1.0, 500)
    a = greedy_kdpp_map(torch.from_numpy(z), torch.from_numpy(q), 40, 2.0, LAM)
    b = greedy_kdpp_map(z, q, 40, 2.0, LAM)
    np.testing.assert_array_equal(a.indices, b.indices)
    assert a.indices.dtype == np.int64 and a.gains.dtype == np.float64


def test_flat_pool_with_exact_ties_breaks_ties_by_smallest_index() -> None:
    """Equal qualities and duplicated windows: every d² ties at first, the bounds are flat."""
    rng = np.random.default_rng(3)
    base = rng.standard_normal((50, 4))
    z = np.concatenate([base, base, base])  # each window three times
    q = np.full(150, 0.5)
    sigma = median_bandwidth(z)
    ref = greedy_kdpp_map_naive(z, q, 20, sigma, 0.1)
    assert ref.indices[0] == 0
    fast64 = greedy_kdpp_map(z, q, 20, sigma, 0.1, dtype=torch.float64, flush_every=8, candidate_block=2)
    np.testing.assert_array_equal(fast64.indices, ref.indices)
    assert len(set(ref.indices % 50)) == 20  # no duplicate window while distinct ones remain


@pytest.mark.parametrize("solver", ["naive", "fast32", "fast64"])
def test_stops_early_when_the_remaining_items_are_spanned(solver: str) -> None:
    """λ = 0 and only 3 distinct windows: after 3 picks every d² is (numerically) 0."""
    rng = np.random.default_rng(0)
    z = np.repeat(rng.standard_normal((3, 5)) * 3.0, 10, axis=0)
    q = np.ones(30)
    sel = SOLVERS[solver](z, q, 6, 1.0, 0.0)
    assert len(sel) == 3
    assert sorted(set(sel.indices // 10)) == [0, 1, 2]
    assert np.isclose(sel.log_det, sel.gains.sum())


def test_large_pool_with_small_k_never_builds_the_n_by_n_kernel() -> None:
    """N = 60k: an N×N float32 kernel would need 14 GB; both paths need O(N k)."""
    rng = np.random.default_rng(0)
    z = rng.standard_normal((60_000, 8)).astype(np.float32)
    q = rng.uniform(0.0, 1.0, 60_000)
    fast = greedy_kdpp_map(z, q, 8, 3.0, LAM)
    naive = greedy_kdpp_map_naive(z, q, 8, 3.0, LAM)
    np.testing.assert_array_equal(fast.indices, naive.indices)


def test_k_zero_and_k_equal_n() -> None:
    z, q, sigma = small_problem(0, n=6)
    assert len(greedy_kdpp_map(z, q, 0, sigma, LAM)) == 0
    assert len(greedy_kdpp_map_naive(z, q, 0, sigma, LAM)) == 0
    full = greedy_kdpp_map(z, q, 6, sigma, LAM, dtype=torch.float64)
    assert sorted(full.indices) == list(range(6))
    np.testing.assert_array_equal(full.indices, greedy_kdpp_map_naive(z, q, 6, sigma, LAM).indices)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"k": 9}, "k must be"), ({"sigma": 0.0}, "sigma"), ({"lam": -1.0}, "lam"), ({"q": -np.ones(8)}, "q must be")],
)
def test_bad_arguments_raise_value_errors(kwargs: dict, message: str) -> None:
    z, q, sigma = small_problem(0)
    args = {"z": z, "q": q, "k": 3, "sigma": sigma, "lam": LAM} | kwargs
    for solver in (greedy_kdpp_map, greedy_kdpp_map_naive):
        with pytest.raises(ValueError, match=message):
            solver(**args)


def test_median_bandwidth_is_the_median_pairwise_distance() -> None:
    rng = np.random.default_rng(0)
    z = rng.standard_normal((300, 5))
    dist = np.sqrt(((z[:, None, :] - z[None, :, :]) ** 2).sum(-1))[np.triu_indices(300, 1)]
    assert median_bandwidth(z) == pytest.approx(np.median(dist), rel=1e-9)
    # subsampled estimate: deterministic for a seed, close to the full median
    big = rng.standard_normal((2000, 5))
    a, b = median_bandwidth(big, max_points=300, rng=1), median_bandwidth(big, max_points=300, rng=1)
    assert a == b
    assert a != median_bandwidth(big, max_points=300, rng=2)
    assert a == pytest.approx(median_bandwidth(big, max_points=2000), rel=0.05)
    # degenerate pools
    assert median_bandwidth(np.zeros((4, 3))) == 1.0
    with pytest.raises(ValueError, match="at least 2"):
        median_bandwidth(np.zeros((1, 3)))


def test_bench_dpp_rows_and_registered_table() -> None:
    from benchmarks import dpp as bench
    from harness import registry

    assert registry._BENCHMARKS["dpp"] is bench.run  # registered on import (no full discovery needed)
    rows = bench.bench_dpp(sizes=(300,), d=16, repeats=1, measure_memory=False)
    (row,) = rows
    assert (row["n"], row["k"], row["reference"]) == (300, 30, "naive float64")
    assert row["same_set"] and row["same_order"] and row["naive_s"] > 0 and row["speedup"] > 0
    lines: list[str] = []
    skipped = bench.run(console_print=lines.append, sizes=300, d=16, repeats=1, measure_memory=False, naive_max_n=100)
    assert skipped[0]["naive_s"] is None and skipped[0]["reference"] == "fast float64" and skipped[0]["same_set"]
    text = "\n".join(lines)
    assert "same set" in text and "300" in text and "naive skipped" in text
