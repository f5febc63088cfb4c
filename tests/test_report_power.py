"""The power maths (harness/report/power.py) against simulation, and the report's detectable-effect
and secondary-measure tables (harness/report/detectable.py) on records with known numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from harness.report.build import main_rows
from harness.report.detectable import detectable_sections
from harness.report.model import Report, ReportOptions
from harness.report.power import TwoLevel, bootstrap_mean_variance, design_power, minimum_detectable_effect, power, two_level
from harness.report.records import load_records
from tests.test_report_helpers import write_run


def _beta(mean: float, variance: float) -> tuple[float, float]:
    """Beta parameters with this mean and variance."""
    common = mean * (1 - mean) / variance - 1
    return mean * common, (1 - mean) * common


def _seed_rates(rng: np.random.Generator, mean: float, between: float, seeds: int, episodes: int, sims: int = 1) -> np.ndarray:
    """sims x seeds observed final rates of the two-level model (Beta true rates, binomial episodes)."""
    true = rng.beta(*_beta(mean, between), size=(sims, seeds)) if between > 0 else np.full((sims, seeds), mean)
    return rng.binomial(episodes, true) / episodes


@pytest.mark.parametrize(("n_x", "sd_x", "n_y", "sd_y"), [(5, 0.10, 5, 0.10), (4, 0.05, 9, 0.20)])
def test_power_and_the_mde_match_a_simulated_welch_test(n_x, sd_x, n_y, sd_y):
    rng = np.random.default_rng(1)
    se2_x, se2_y = sd_x**2 / n_x, sd_y**2 / n_y
    mde = minimum_detectable_effect(se2_x, n_x, se2_y, n_y)
    assert power(mde, se2_x, n_x, se2_y, n_y) == pytest.approx(0.8, abs=1e-6)
    for effect, expected in ((mde, 0.8), (mde / 2, power(mde / 2, se2_x, n_x, se2_y, n_y))):
        x = rng.normal(effect, sd_x, size=(20_000, n_x))
        y = rng.normal(0.0, sd_y, size=(20_000, n_y))
        rejected = stats.ttest_ind(x, y, axis=1, equal_var=False).pvalue < 0.05
        assert rejected.mean() == pytest.approx(expected, abs=0.03)  # the noncentral t at the expected Welch df: ~2 points high at 5 seeds


def test_the_mde_tends_to_the_normal_formula_with_many_seeds():
    se2 = 0.01 / 400
    assert minimum_detectable_effect(se2, 400, se2, 400) == pytest.approx((stats.norm.ppf(0.975) + stats.norm.ppf(0.8)) * math.sqrt(2 * se2), rel=0.005)
    assert math.isnan(minimum_detectable_effect(se2, 1, se2, 5))
    assert math.isnan(minimum_detectable_effect(0.0, 5, 0.0, 5))  # all failures on both sides: no noise estimate, no MDE


def test_two_level_recovers_known_between_and_episode_variances():
    rng = np.random.default_rng(2)
    rates = _seed_rates(rng, 0.3, 0.01, 20_000, 20)[0]
    model = two_level(rates, np.full(rates.size, 20))
    assert model.mean == pytest.approx(0.3, abs=0.003)
    assert model.between == pytest.approx(0.01, abs=0.0006)
    assert model.within == pytest.approx(0.3 * 0.7 - 0.01, abs=0.003)
    assert model.seed_variance(20) == pytest.approx(float(np.var(rates, ddof=1)), rel=1e-9)  # at the records' own design: s²
    assert two_level(rates[:5], None).seed_level


@pytest.mark.parametrize("between", [0.0, 0.01])
def test_the_two_level_bootstrap_counts_the_episode_noise_once(between):
    """Its variance of a mean over seeds is the model's V(m) / n, for a method whose seeds differ (τ² > 0)
    and one whose seeds are alike (τ² = 0, where resampling the observed rates and then their
    episodes would count the episode noise twice: about twice the variance)."""
    rng = np.random.default_rng(3)
    seeds, episodes = 400, 20
    rates = _seed_rates(rng, 0.3, between, seeds, episodes)[0]
    counts = np.full(seeds, episodes)
    model = two_level(rates, counts)
    bootstrap = bootstrap_mean_variance(rates, counts, 4000, np.random.default_rng(0))
    assert bootstrap == pytest.approx(model.seed_variance(episodes) / seeds, rel=0.08)
    truth = (between + (0.3 * 0.7 - between) / episodes) / seeds
    assert bootstrap == pytest.approx(truth, rel=0.15)
    naive = rng.binomial(episodes, rates[rng.integers(0, seeds, size=(4000, seeds))]).mean(axis=1) / episodes
    if between == 0.0:
        assert np.var(naive) > 1.6 * bootstrap  # what the rescaling avoids


def test_without_episode_counts_the_bootstrap_is_the_seed_level_one():
    rates = np.array([0.05, 0.30, 0.05, 0.10, 0.10])
    assert bootstrap_mean_variance(rates, None, 20_000, np.random.default_rng(0)) == pytest.approx(np.var(rates, ddof=1) / 5, rel=0.05)


def test_design_power_grows_with_episodes_up_to_the_between_seed_limit():
    x = TwoLevel(0.3, 0.004, 0.2, 5, 20.0)
    y = TwoLevel(0.15, 0.004, 0.12, 5, 20.0)
    powers = [design_power(0.15, x, y, 5, m) for m in (10, 20, 100, 100_000)]
    assert powers == sorted(powers)
    limit = power(0.15, 0.004 / 5, 5, 0.004 / 5, 5)
    assert powers[-1] < limit and powers[-1] == pytest.approx(limit, abs=0.01)


def _records(tmp_path, rates: dict[str, list[float]], episodes: int | None = 20, task: str = "nut_assembly") -> None:
    for method, values in rates.items():
        for seed, rate in enumerate(values):
            columns = {"return": 100 * rate + seed, "max_stage": 1 + rate} | ({"episodes": episodes} if episodes else {})
            write_run(tmp_path, method, task, seed, (0.0, 0.0, rate), eval_columns=columns)


def _tables(results, reps: int = 300) -> Report:
    """The headline-side tables alone (detectable.py), over the records under `results`."""
    report = Report()
    detectable_sections(report, main_rows(load_records(results).runs, variants=False), ReportOptions(results=results, reps=reps))
    return report


def test_the_report_gives_each_headline_comparison_its_mde_and_the_secondary_measures(tmp_path):
    rates = {"e2dt": [0.10, 0.25, 0.15, 0.30, 0.20], "dt": [0.05, 0.30, 0.05, 0.10, 0.10]}
    _records(tmp_path / "a", rates)
    report = _tables(tmp_path / "a")
    rows = {(r["item"], r["method"], r["metric"]): r for r in report.rows}
    counts = np.full(5, 20)
    se2 = [bootstrap_mean_variance(np.array(rates[m]), counts, 300, np.random.default_rng(0)) for m in ("e2dt", "dt")]
    assert rows[("headline_detectable", "e2dt", "mde_points_80_power")]["value"] == pytest.approx(100 * minimum_detectable_effect(se2[0], 5, se2[1], 5), rel=1e-9)
    table = report.files["tables/headline_detectable.md"].decode()
    assert "| NutAsm — E²DT | 5 / 5 | 20 / 20 |" in table and "seed level only" not in table
    secondary = rows[("headline_secondary", "dt", "final_return")]
    assert secondary["value"] == pytest.approx(np.mean([100 * r + s for s, r in enumerate(rates["dt"])])) and secondary["ci_low"] < secondary["value"] < secondary["ci_high"]
    assert rows[("headline_secondary", "e2dt", "final_max_stage")]["value"] == pytest.approx(1.2)
    assert "| NutAsm — DT | 5 | 12.0 [" in report.files["tables/headline_secondary.md"].decode()

    _records(tmp_path / "b", rates, episodes=None)  # records without episode counts: seed level only, flagged
    flat = _tables(tmp_path / "b").files["tables/headline_detectable.md"].decode()
    assert "seed level only" in flat and "*" in next(line for line in flat.splitlines() if line.startswith("| NutAsm"))
