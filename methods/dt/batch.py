"""What one DT update draws from the replay buffer: a `SampledBatch` (window ids and importance
weights), drawn with a run's named random streams (`seed_sequence`). The samplers
(methods/dt/sampling/) return it and the training loop (methods/dt/training.py) extends it, so it
lives here, below both: the loop imports no sampler module."""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np


@dataclass
class SampledBatch:
    ids: np.ndarray  # [B] global window ids into the buffer
    weights: np.ndarray  # [B] importance weights ω, Σ = 1
    from_selected: np.ndarray | None = None  # [B] bool: drawn from the selected subset Y (mixed replay)


def seed_sequence(seed: int, stream: str) -> np.random.Generator:
    """A Generator for one named random stream of a run (independent of the other streams)."""
    return np.random.default_rng([int(seed), zlib.crc32(stream.encode())])
