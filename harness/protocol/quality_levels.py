"""Quality levels of the shared offline logs: how the scripted expert is corrupted.

The mix gives the logs the redundancy (many near-identical expert motions) and the rare
critical phases (recoveries, near misses, failures right before a grasp or an insertion)
that the paper's sampler is meant to find.

- expert:     the scripted expert as it is.
- noisy:      expert action + Gaussian noise (sigma 0.3 x the task's `action_noise_scale`:
              0.5 on ManiSkill, whose actions are twice as large), clipped to [-1, 1].
- perturbed:  expert, interrupted by random-action segments (each step starts one with
              probability 0.03; a segment lasts 5-20 steps of uniform random actions); the
              closed-loop expert then recovers from wherever it ended up.
- early_stop: a near-miss. A critical stage s is drawn uniformly from the task's stages strictly
              between the first and the last (e.g. nut_assembly: grasp, transport or align);
              the expert runs until the episode first reaches stage >= s, then the arm stops
              (zero motion) with the gripper command held for EARLY_STOP_DWELL steps, and the
              logged episode ends there. It thus fails *in* a critical phase, before the
              expert's own time to success, and adds only a few frozen steps to the logs (held
              to the horizon, the frozen steps were a tenth of nut_assembly's logs, all at
              critical states, and the DT learned to stop there). Tasks with fewer than three
              stages (or an env without stage labels) fall back to a stop time drawn uniformly
              in [0.3, 0.8] of the horizon. (Until 2026-12 the stop time was always that
              fraction of the horizon, which came after the expert's success on most tasks;
              logs made with it have other file names, see harness/logs/cache.py, LogsSpec.)
- random:     near-random: uniform random actions, with the expert's action on 15% of steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NOISE_SIGMA = 0.3
SEGMENT_START_P = 0.03
SEGMENT_LENGTH = (5, 20)
EARLY_STOP_RANGE = (0.3, 0.8)
EARLY_STOP_DWELL = 10  # early_stop: steps held after the stop before the logged episode ends
EARLY_STOP_VERSION = "stage-triggered-dwell10"  # part of the logs file name (harness/logs/cache.py, LogsSpec)
RANDOM_EXPERT_SHARE = 0.15


@dataclass
class Corruptor:
    """Per-episode state of one quality level's corruption of the expert's actions."""

    level: str
    rng: np.random.Generator
    horizon: int
    noise_sigma: float = NOISE_SIGMA
    n_stages: int = 0  # the task's number of stage labels (early_stop stops at one of them)
    segment_left: int = 0
    stop_stage: int = -1  # early_stop: stop on reaching this stage (-1: use stop_at instead)
    stop_at: int = -1  # early_stop: stop at this step (fallback without stages)
    stopped: bool = False
    held_steps: int = 0  # early_stop: steps acted since the stop
    held: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.level == "early_stop":
            if self.n_stages >= 3:
                self.stop_stage = int(self.rng.integers(1, self.n_stages - 1))
            else:
                lo, hi = EARLY_STOP_RANGE
                self.stop_at = int(self.rng.uniform(lo, hi) * self.horizon)

    @property
    def finished(self) -> bool:
        """True when the logged episode should end here (early_stop, after its dwell)."""
        return self.level == "early_stop" and self.held_steps >= EARLY_STOP_DWELL

    def act(self, expert_action: np.ndarray, t: int, stage: int = 0) -> np.ndarray:
        """The corrupted action at step t, given the expert's action and the stage label of the
        current state (info["stage"] of the previous step; 0 right after reset)."""
        a = np.asarray(expert_action, dtype=np.float32)
        if self.level == "expert":
            out = a
        elif self.level == "noisy":
            out = a + self.rng.normal(0.0, self.noise_sigma, size=a.shape)
        elif self.level == "perturbed":
            if self.segment_left == 0 and self.rng.random() < SEGMENT_START_P:
                self.segment_left = int(self.rng.integers(SEGMENT_LENGTH[0], SEGMENT_LENGTH[1] + 1))
            if self.segment_left > 0:
                self.segment_left -= 1
                out = self.rng.uniform(-1.0, 1.0, size=a.shape)
            else:
                out = a
        elif self.level == "early_stop":
            if not self.stopped:
                self.stopped = int(stage) >= self.stop_stage if self.stop_stage >= 0 else t >= self.stop_at
            if not self.stopped:
                out = a
            else:
                if self.held is None:
                    self.held = a.copy()
                self.held_steps += 1
                out = np.zeros_like(a)
                out[-1] = self.held[-1]
        elif self.level == "random":
            out = a if self.rng.random() < RANDOM_EXPERT_SHARE else self.rng.uniform(-1.0, 1.0, size=a.shape)
        else:
            raise ValueError(f"unknown quality level {self.level!r}")
        return np.clip(out, -1.0, 1.0).astype(np.float32)


def allocate_levels(mix: dict[str, float], episodes: int, rng: np.random.Generator) -> list[str]:
    """Exactly round(fraction * episodes) episodes per level (largest remainder), shuffled."""
    names = sorted(mix)
    exact = np.array([mix[n] * episodes for n in names])
    counts = np.floor(exact).astype(int)
    for i in np.argsort(-(exact - counts), kind="stable")[: episodes - counts.sum()]:
        counts[i] += 1
    levels = [n for n, c in zip(names, counts, strict=True) for _ in range(c)]
    rng.shuffle(levels)
    return levels
