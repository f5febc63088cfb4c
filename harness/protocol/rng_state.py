"""Capture and restore the global RNG states (python, numpy, torch CPU and every CUDA device)
for exact resumes.

The CUDA generators (dropout masks and sampling noise drawn on the GPU) are captured whenever
the process has used CUDA (`torch.cuda.is_initialized()`: a `--device cpu` run on a GPU node
does not create a CUDA context just to read them; an unused generator is still as seeded, which
the resumed process's `seed_everything` reproduces); a checkpoint written on a CUDA node and restored on one restores them too.
Restoring a state with CUDA generators where no CUDA device exists (a resume moved to a CPU
node, which the runner refuses unless `--allow-device-change`) restores the CPU generators only;
a state without them restored on a CUDA node leaves the CUDA generators as seeded.
"""

from __future__ import annotations

import random
from typing import Any

import numpy as np
import torch


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % (2**32))
    torch.manual_seed(seed)  # seeds every CUDA device's generator too


def capture_rng_state() -> dict[str, Any]:
    state: dict[str, Any] = {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng_state(state: dict[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    cuda_states = state.get("cuda")
    if cuda_states and torch.cuda.is_available():
        count = min(len(cuda_states), torch.cuda.device_count())
        for index in range(count):
            torch.cuda.set_rng_state(cuda_states[index], index)
