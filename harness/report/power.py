"""Power of a comparison of two methods' mean final success, under a two-level model of a run.

The model. Run (seed) s of a method has a true success rate θ_s, spread around the method's mean
μ with the between-seed variance τ²; its final evaluation's m episodes succeed independently with
probability θ_s (binomial episode noise). A seed's observed rate p̂_s therefore has the variance

    V(m) = τ² + w / m,    w = E[θ(1 − θ)]  (the mean episode variance),

and a method's mean over n seeds the variance V(m) / n. More episodes shrink only w / m; the
between-seed part τ² needs seeds.

The components from records (`two_level`), per method and task, by moments: μ̂ the mean of the
seeds' rates; w_s = p̂_s (1 − p̂_s) m_s / (m_s − 1), unbiased for θ_s (1 − θ_s); ŵ their mean;
τ̂² = max(0, s² − mean(w_s / m_s)), s² the seeds' sample variance. A seed's success count is its
rate times its episodes, so eval.csv's `success_once` and `episodes` hold all there is of its
episodes' outcomes: records of any age have both levels (the records' episode counts may
differ between seeds). Without episode counts only the seed level is known: V = s² at the
records' own design (`seed_level`).

The test whose power is computed: the difference of the two methods' mean rates over seeds,
two-sided at α = 0.05, with Welch's t (unequal variances, Welch–Satterthwaite df); its power by
the noncentral t (`power`), the minimum detectable effect (MDE) the effect at which it is 80 %
(`minimum_detectable_effect`). Unpaired: the two methods' runs are separate trainings (seed s of
one method shares only its reset seeds with seed s of another), and the report's other
statistics (rliable's stratified independent bootstrap) treat them as unpaired too; a positive
correlation within a seed number would make a paired test more powerful, so unpaired is the
conservative choice. The evaluation episodes are shared too (every method resets episode i with
the same seed), which again can only help a paired analysis.

The bootstrap (`bootstrap_mean_variance`): the variance of a method's mean rate by resampling
seeds, then each seed's episodes. Resampling the observed rates themselves would count the
episode noise twice (an observed rate already carries it), so the seed level draws from the
seeds' rates shrunk towards μ̂ until their spread is τ̂² (a two-level bootstrap of the residual
kind, with the level-2 residuals rescaled to the estimated between-group variance: Carpenter,
Goldstein and Rasbash 2003, JRSS C 52(4)), and the episode level draws the drawn seed's m_s
episodes binomially around its rate. Its answer is the model's V(m) / n up to the resampling
noise (tested); it is what the report's MDE uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

ALPHA = 0.05
TARGET_POWER = 0.8


@dataclass(frozen=True)
class TwoLevel:
    """A method's final success on one task as the two-level model sees it (fractions)."""

    mean: float  # μ̂
    between: float  # τ̂², the between-seed variance of the true rates
    within: float  # ŵ, the mean episode variance E[θ(1 − θ)]
    seeds: int  # seeds it was estimated from (0: a prior)
    episodes: float  # the records' final-evaluation episodes per seed (mean; NaN: unknown)
    seed_level: bool = False  # no episode counts: `between` is the whole seed variance at the records' design

    def seed_variance(self, episodes: float) -> float:
        """V(m): the variance of one seed's observed rate with `episodes` final-evaluation episodes."""
        if self.seed_level:
            return self.between
        return self.between + self.within / episodes


def two_level(rates: np.ndarray, episodes: np.ndarray | None) -> TwoLevel:
    """The components from the seeds' final rates and final-evaluation episode counts (>= 2 seeds;
    `episodes` None or with a NaN: seed level only)."""
    rates = np.asarray(rates, dtype=float)
    n = rates.size
    if n < 2:
        raise ValueError("the two-level components need at least 2 seeds")
    spread = float(np.var(rates, ddof=1))
    counts = None if episodes is None else np.asarray(episodes, dtype=float)
    if counts is None or np.isnan(counts).any() or (counts < 2).any():
        return TwoLevel(float(rates.mean()), spread, math.nan, n, math.nan, seed_level=True)
    per_seed = rates * (1.0 - rates) * counts / (counts - 1.0)
    between = max(0.0, spread - float(np.mean(per_seed / counts)))
    return TwoLevel(float(rates.mean()), between, float(per_seed.mean()), n, float(counts.mean()))


def welch_df(se2_x: float, n_x: int, se2_y: float, n_y: int) -> float:
    """Welch–Satterthwaite degrees of freedom of a difference of two means with squared standard
    errors se2_x, se2_y over n_x, n_y seeds."""
    total = se2_x + se2_y
    parts = (se2_x**2 / (n_x - 1) if se2_x > 0 else 0.0) + (se2_y**2 / (n_y - 1) if se2_y > 0 else 0.0)
    return total**2 / parts if parts > 0 else float(n_x + n_y - 2)


def power(effect: float, se2_x: float, n_x: int, se2_y: float, n_y: int, alpha: float = ALPHA) -> float:
    """Power of the two-sided Welch test at `alpha` to detect a difference of means `effect`
    (same units as the standard errors), by the noncentral t."""
    se = math.sqrt(se2_x + se2_y)
    if se == 0:
        return 1.0 if effect != 0 else alpha
    df = welch_df(se2_x, n_x, se2_y, n_y)
    critical = stats.t.ppf(1 - alpha / 2, df)
    shift = abs(effect) / se
    upper = float(stats.nct.sf(critical, df, shift))
    lower = float(stats.nct.cdf(-critical, df, shift))  # scipy's nct gives NaN far out in a tail
    upper = float(stats.norm.sf(critical - shift)) if math.isnan(upper) else upper
    return upper + (0.0 if math.isnan(lower) else lower)


def minimum_detectable_effect(se2_x: float, n_x: int, se2_y: float, n_y: int, target: float = TARGET_POWER, alpha: float = ALPHA) -> float:
    """The smallest difference of means the test detects with power `target`: NaN below 2 seeds a
    side, and NaN when neither side varies at all (every episode of every seed the same outcome,
    e.g. all failures): there the records estimate no noise at all, which is no estimate of it."""
    if n_x < 2 or n_y < 2:
        return math.nan
    se = math.sqrt(se2_x + se2_y)
    if se == 0:
        return math.nan
    return float(optimize.brentq(lambda d: power(d, se2_x, n_x, se2_y, n_y, alpha) - target, 0.0, 50.0 * se, xtol=1e-10 * se))


def design_power(effect: float, x: TwoLevel, y: TwoLevel, seeds: int, episodes: int, alpha: float = ALPHA) -> float:
    """Power of a new comparison with `seeds` seeds a method and `episodes` final-evaluation episodes a seed."""
    return power(effect, x.seed_variance(episodes) / seeds, seeds, y.seed_variance(episodes) / seeds, seeds, alpha)


def bootstrap_mean_variance(rates: np.ndarray, episodes: np.ndarray | None, reps: int, rng: np.random.Generator) -> float:
    """The variance of a method's mean final rate over its seeds, by the two-level bootstrap of
    the module docstring (seeds, then episodes); seed level alone without episode counts."""
    rates = np.asarray(rates, dtype=float)
    n = rates.size
    model = two_level(rates, episodes)
    seeds = rng.integers(0, n, size=(reps, n))
    if model.seed_level:
        return float(np.var(rates[seeds].mean(axis=1), ddof=1)) * n / (n - 1)  # the seed-level bootstrap, de-biased to s² / n
    spread = float(np.var(rates))  # the spread the seed level draws from (the empirical distribution's)
    shrink = math.sqrt(model.between / spread) if spread > 0 else 0.0
    true_rates = np.clip(model.mean + shrink * (rates - model.mean), 0.0, 1.0)
    counts = np.asarray(episodes, dtype=np.int64)
    drawn = rng.binomial(counts[seeds], true_rates[seeds]) / counts[seeds]
    return float(np.var(drawn.mean(axis=1), ddof=1))
