"""Statistics the rliable way: seeds are the runs; stratified-bootstrap 95% CIs.

rliable 1.2's bootstraps draw their resampling indices from NumPy's *global* RNG
(`np.random.choice` in `StratifiedBootstrap.update_indices`), whatever `random_state` says,
so every rliable call here runs inside `seeded()`: the global RNG is set to BOOTSTRAP_SEED
just before the call and restored after it. Each estimate is therefore a function of its own
scores only (adding a method or a task to the records changes no other number).

Conventions:
    CI        95% percentile interval of `reps` stratified-bootstrap replicates (rliable's
              default method), reported as (low, high); tables print mean [low, high].
    n < 2     no CI (a bootstrap of one run is a point): low = high = NaN.
    IQM       rliable's `metrics.aggregate_iqm` (25% trimmed mean over runs x tasks); the
              statistics handed to the bootstrap are vectorised equivalents of rliable's
              metrics (tests check they give the same numbers), because rliable's own call
              scipy once per replicate and per task, minutes for a full report.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

BOOTSTRAP_SEED = 0
DEFAULT_REPS = 2000
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Estimate:
    value: float
    low: float
    high: float
    n: int

    @property
    def has_ci(self) -> bool:
        return not (math.isnan(self.low) or math.isnan(self.high))

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2 if self.has_ci else float("nan")

    def scaled(self, factor: float) -> Estimate:
        return Estimate(self.value * factor, self.low * factor, self.high * factor, self.n)


@contextmanager
def seeded(seed: int = BOOTSTRAP_SEED) -> Iterator[None]:
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def interval_estimates(scores: np.ndarray | list[np.ndarray], func: Callable[..., np.ndarray], reps: int) -> tuple[np.ndarray, np.ndarray]:
    """rly.get_interval_estimates on one entry, seeded: (point estimates, 2 x k CI array)."""
    from rliable import library as rly

    with seeded():
        points, intervals = rly.get_interval_estimates({"x": scores}, func, reps=reps, confidence_interval_size=CONFIDENCE)
    return np.atleast_1d(np.asarray(points["x"], dtype=float)), np.asarray(intervals["x"], dtype=float).reshape(2, -1)


def iqm(scores: np.ndarray) -> float:
    """rliable's `metrics.aggregate_iqm` (scipy trim_mean, 25% cut at each end, over all runs x
    tasks), computed by sorting: the same numbers up to float summation order (tested)."""
    flat = np.sort(np.asarray(scores, dtype=float).ravel())
    cut = int(0.25 * flat.size)
    return float(flat[cut : flat.size - cut].mean())


def mean_and_iqm(scores: np.ndarray) -> np.ndarray:
    return np.array([float(np.mean(scores)), iqm(scores)])


def iqm_and_mean(scores: np.ndarray) -> np.ndarray:
    return np.array([iqm(scores), float(np.mean(scores))])


def task_estimates(values: np.ndarray, reps: int = DEFAULT_REPS) -> tuple[Estimate, Estimate] | None:
    """(mean, IQM) over one task's seeds, each with its stratified-bootstrap CI, from ONE
    rliable call (both statistics of the same replicates: the resampling indices do not depend
    on the statistic, so the mean's CI is the one `func=aggregate_mean` alone would give)."""
    values = np.asarray(values, dtype=float)
    values = values[~np.isnan(values)]
    if values.size == 0:
        return None
    matrix = values.reshape(-1, 1)
    if values.size < 2:
        point = mean_and_iqm(matrix)
        return Estimate(float(point[0]), math.nan, math.nan, 1), Estimate(float(point[1]), math.nan, math.nan, 1)
    points, intervals = interval_estimates(matrix, mean_and_iqm, reps)
    n = int(values.size)
    return Estimate(float(points[0]), float(intervals[0, 0]), float(intervals[1, 0]), n), Estimate(float(points[1]), float(intervals[0, 1]), float(intervals[1, 1]), n)


def mean_estimate(values: np.ndarray, reps: int = DEFAULT_REPS) -> Estimate | None:
    """Mean over seeds with its stratified-bootstrap CI (one task: a plain bootstrap over runs)."""
    both = task_estimates(values, reps)
    return both[0] if both is not None else None


def iqm_estimate(values: np.ndarray, reps: int = DEFAULT_REPS) -> Estimate | None:
    both = task_estimates(values, reps)
    return both[1] if both is not None else None


def aggregate_estimates(matrix: np.ndarray, reps: int = DEFAULT_REPS) -> tuple[Estimate, Estimate]:
    """(IQM, mean) over a runs x tasks matrix with stratified-bootstrap CIs."""
    n = int(matrix.shape[0])
    if n < 2:
        point_iqm, point_mean = iqm_and_mean(matrix)
        return Estimate(float(point_iqm), math.nan, math.nan, n), Estimate(float(point_mean), math.nan, math.nan, n)
    points, intervals = interval_estimates(matrix, iqm_and_mean, reps)
    return (Estimate(float(points[0]), float(intervals[0, 0]), float(intervals[1, 0]), n), Estimate(float(points[1]), float(intervals[0, 1]), float(intervals[1, 1]), n))


def iqm_per_point(scores: np.ndarray) -> np.ndarray:
    """IQM at each evaluation point of a runs x tasks x points array: the numbers of
    `metrics.aggregate_iqm(scores[..., j])` (scipy's trim_mean: drop int(0.25 n) values at each
    end, average the rest) for every j, in one vectorised call (tested equal)."""
    flat = np.sort(scores.reshape(-1, scores.shape[-1]), axis=0)
    cut = int(0.25 * flat.shape[0])
    return flat[cut : flat.shape[0] - cut].mean(axis=0)


def probability_of_improvement_fast(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """`metrics.probability_of_improvement`, vectorised: per task the Mann-Whitney U of x over y
    divided by n_x n_y, i.e. P(X > Y) + P(X = Y) / 2 over all pairs of runs (0.5 for identical
    score arrays, as rliable's special case), averaged over tasks. Same numbers (tested equal),
    without a scipy call per task per bootstrap replicate."""
    x = scores_x[:, None, :]
    y = scores_y[None, :, :]
    u = (x > y).sum(axis=(0, 1)) + 0.5 * (x == y).sum(axis=(0, 1))
    return float(np.mean(u / (scores_x.shape[0] * scores_y.shape[0])))


def score_distribution(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """rliable's default profile (fraction of runs x tasks with score > tau), vectorised over taus."""
    return (scores.reshape(-1, 1) > np.asarray(taus).reshape(1, -1)).mean(axis=0)


def iqm_curve(scores: np.ndarray, reps: int = DEFAULT_REPS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(IQM, low, high) per evaluation point of a runs x tasks x points array."""
    if scores.shape[0] < 2:
        point = iqm_per_point(scores)
        nan = np.full_like(point, np.nan)
        return point, nan, nan
    points, intervals = interval_estimates(scores, iqm_per_point, reps)
    return points, intervals[0], intervals[1]


def performance_profile(scores: np.ndarray, taus: np.ndarray, reps: int = DEFAULT_REPS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rly.create_performance_profile: score distributions (the fraction of runs x tasks whose
    score exceeds tau), computed by `score_distribution` (rliable's default, vectorised)."""
    from rliable import library as rly

    with seeded():
        profiles, cis = rly.create_performance_profile({"x": scores}, taus, custom_profile_func=score_distribution, reps=reps, confidence_interval_size=CONFIDENCE)
    return np.asarray(profiles["x"], dtype=float), np.asarray(cis["x"][0], dtype=float), np.asarray(cis["x"][1], dtype=float)


def side_of_half(p: Estimate) -> str | None:
    """Where a probability's CI lies against 0.5: "above", "below", "contains", or None without a CI
    (the one rule of every verdict on a probability of improvement: headline, claims, statements)."""
    if not p.has_ci:
        return None
    return "above" if p.low > 0.5 else "below" if p.high < 0.5 else "contains"


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray, reps: int = DEFAULT_REPS) -> Estimate:
    """P(X > Y) averaged over tasks (rliable's metric), CI by the stratified independent bootstrap."""
    n = int(min(scores_x.shape[0], scores_y.shape[0]))
    if n < 2:
        return Estimate(probability_of_improvement_fast(scores_x, scores_y), float("nan"), float("nan"), n)
    points, intervals = interval_estimates([scores_x, scores_y], probability_of_improvement_fast, reps)
    return Estimate(float(points[0]), float(intervals[0, 0]), float(intervals[1, 0]), n)


def first_step_reaching(env_steps: np.ndarray, success: np.ndarray, threshold: float) -> float:
    """The first evaluation's env-step count with success >= threshold (inf if never)."""
    hits = np.flatnonzero(np.asarray(success, dtype=float) >= threshold - 1e-12)
    return float(env_steps[hits[0]]) if hits.size else math.inf


def median_steps(first_steps: list[float]) -> float:
    """Median over seeds, a seed that never reached the threshold counted as +inf (so the
    median is finite only if at least half of the seeds reached it)."""
    ordered = sorted(first_steps)
    k = len(ordered)
    if k == 0:
        return math.nan
    mid = k // 2
    if k % 2:
        return ordered[mid]
    low, high = ordered[mid - 1], ordered[mid]
    return math.inf if math.isinf(high) else (low + high) / 2
