"""`--deterministic`: the same seed gives the same records on a device.

On: `torch.use_deterministic_algorithms(True)` (an op with no deterministic kernel raises
instead of silently varying), `cudnn.deterministic = True`, `cudnn.benchmark = False` and
`CUBLAS_WORKSPACE_CONFIG=:4096:8` (cuBLAS's reductions in a fixed order; it must be set before
the process's first cuBLAS call, so the runner applies this before building any model).

Default (`--deterministic` not given): on for the CPU, where PyTorch's kernels are already
deterministic for a fixed torch thread count and the flags cost nothing; off for CUDA, where
PyTorch's reproducibility notes say deterministic kernels can be slower (cuDNN's benchmark
autotuner is off, some scatter/index ops fall back to slower serial kernels) and cuBLAS's fixed
workspace costs about 24 MiB of GPU memory per stream. `--deterministic` turns it on for CUDA
too; `--no-deterministic` turns it off everywhere.
"""

from __future__ import annotations

import os

import torch

CUBLAS_WORKSPACE = ":4096:8"


def resolve_deterministic(device: str, requested: bool | None) -> bool:
    """The mode a run on `device` (cpu or cuda) uses: the user's choice, else on for cpu only."""
    return (device == "cpu") if requested is None else bool(requested)


def apply_determinism(enabled: bool) -> None:
    """Set PyTorch's global determinism switches for the run about to start in this process."""
    if enabled:
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", CUBLAS_WORKSPACE)
    torch.use_deterministic_algorithms(enabled)
    torch.backends.cudnn.deterministic = enabled
    torch.backends.cudnn.benchmark = False
