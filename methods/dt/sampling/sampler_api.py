"""What an experience sampler is to the DT learner: it picks each mini-batch's windows from the
replay buffer D and their importance weights ω (self-normalised: Σ_i ω_i = 1 in the batch).

A sampler owns its random generators and its state (current subset Y, refresh counters,
priorities, a lagged target net, ...), all of which go into the run's checkpoint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from methods.dt.batch import SampledBatch, seed_sequence
from methods.dt.learner import DTLearner, UpdateStats
from methods.dt.replay import BufferChange, ReplayBuffer, WindowBatch

SelectionLogger = Callable[..., None]

__all__ = ["ExperienceSampler", "SampledBatch", "SelectionLogger", "seed_sequence"]  # SampledBatch, seed_sequence: methods/dt/batch.py


class ExperienceSampler:
    """Base class: uniform windows of D, ω = 1/B. Subclasses override `sample` and friends."""

    name = "uniform"
    rng_stream = "uniform"  # samplers sharing a stream draw the same first pool for the same seed

    def __init__(self, cfg: dict[str, Any], seed: int, n_stages: int, log_selection: SelectionLogger | None = None, stream: str | None = None) -> None:
        self.cfg = cfg
        self.rng = seed_sequence(seed, stream or f"sampler/{self.rng_stream}")
        self.n_stages = max(int(n_stages), 1)
        self.log_selection = log_selection or (lambda **row: None)

    @classmethod
    def check_config(cls, cfg: dict[str, Any]) -> None:
        """Raise UserError naming the bad value (called once at the start of a run)."""

    def set_schedule(self, planned_updates: int) -> None:
        """The number of online updates the run plans (for schedules such as ReLo's β annealing)."""

    def on_buffer_change(self, buffer: ReplayBuffer, change: BufferChange) -> None:
        """Called after every `buffer.add` (new windows at the end, evicted ones at the front)."""

    def sample(self, buffer: ReplayBuffer, learner: DTLearner, batch_size: int, update: int) -> SampledBatch:
        ids = self.rng.integers(0, buffer.n_windows, size=batch_size)
        return SampledBatch(ids, np.full(batch_size, 1.0 / batch_size))

    def after_update(self, buffer: ReplayBuffer, learner: DTLearner, batch: SampledBatch, windows: WindowBatch, stats: UpdateStats) -> None:
        """Called after the gradient step on `batch`."""

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]
