"""The grid of designs (seeds a method x final-evaluation episodes a run) that reach the target
power for every comparison, and the cheapest of them.

A comparison is a method against the baseline (the first method given) on one task; its power
for a design is power.py's `design_power`: the two methods' two-level variances (between-seed
variance plus binomial episode noise over the final evaluation's episodes), Welch's two-sided
test at α = 0.05, unpaired. Every method runs the same seeds and the same budget (a budget's
final_eval_episodes is one number for all its runs), so one design serves every comparison and
it must reach the target for the weakest. For each seed count the fewest episodes that do so
(power grows with episodes, up to the between-seed limit, so some seed counts reach it with no
number of episodes); the cheapest design is the one whose grid ends soonest with the given
workers (run_cost.py), or, without run profiles, the fewest seeds, then episodes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from harness.report.power import TARGET_POWER, TwoLevel, design_power

MAX_SEEDS = 100
MAX_EPISODES = 1000
EPISODE_STEP = 10  # final-evaluation episode counts tried: the budget's eval_episodes, then multiples of 10


@dataclass(frozen=True)
class Comparison:
    task: str
    method: str
    baseline: str
    ours: TwoLevel
    theirs: TwoLevel


@dataclass(frozen=True)
class Design:
    seeds: int
    episodes: int
    power: float  # the weakest comparison's
    wall_s: float  # NaN: no run profile for some method and task


def episode_counts(eval_episodes: int) -> list[int]:
    return sorted({eval_episodes} | set(range(EPISODE_STEP, MAX_EPISODES + 1, EPISODE_STEP)) - set(range(eval_episodes)))


def weakest_power(comparisons: list[Comparison], effect: float, seeds: int, episodes: int) -> float:
    return min(design_power(effect, c.ours, c.theirs, seeds, episodes) for c in comparisons)


def designs(comparisons: list[Comparison], effect: float, eval_episodes: int, wall_s: Callable[[int, int], float], target: float = TARGET_POWER) -> list[Design]:
    """For every seed count from 2 to MAX_SEEDS that can reach `target`, the fewest final episodes that do."""
    counts = episode_counts(eval_episodes)
    found = []
    for seeds in range(2, MAX_SEEDS + 1):
        if weakest_power(comparisons, effect, seeds, counts[-1]) < target:
            continue
        low, high = 0, len(counts) - 1  # power grows with episodes: the first count reaching the target, by bisection
        while low < high:
            middle = (low + high) // 2
            low, high = (low, middle) if weakest_power(comparisons, effect, seeds, counts[middle]) >= target else (middle + 1, high)
        episodes = counts[low]
        found.append(Design(seeds, episodes, weakest_power(comparisons, effect, seeds, episodes), wall_s(seeds, episodes)))
        if episodes == counts[0]:  # more seeds than this only cost more
            break
    return found


def cheapest(found: list[Design]) -> Design | None:
    if not found:
        return None
    if any(math.isnan(d.wall_s) for d in found):
        return min(found, key=lambda d: (d.seeds, d.episodes))
    return min(found, key=lambda d: (d.wall_s, d.seeds))
