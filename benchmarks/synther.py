"""`harness bench synther`: the cost of one SynthER retrain + refill cycle, and its fidelity.

On the task's shared offline logs at the chosen budget's synther config: train a freshly
initialised diffusion model (the budget's `diffusion_steps`), generate `synthetic_size`
transitions, and check them (methods/synther/fidelity.py), `repeats` times with seeds 0, 1, ...

    harness bench synther [--set task=lift] [--set budget=quick] [--set repeats=1] [--set threads=1]
      [--set data_dir=DIR] [--set device=cpu] [--set overrides='["diffusion_steps=1000"]']
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.registry import register_benchmark


def cycle(task_name: str, budget_name: str, seed: int, data_dir: Path, device: str, overrides: list[tuple[str, Any]]) -> dict[str, float]:
    from harness.logs.cache import LogsSpec, load_or_make_logs
    from harness.method_config import resolve_config
    from harness.protocol.budget import get_budget
    from harness.registry import get_task
    from methods.synther.diffusion import DiffusionSettings, TransitionDiffusion
    from methods.synther.fidelity import fidelity
    from methods.synther.method_synther import SynthER
    from methods.synther.normalizer import transitions_from_trajectories

    task = get_task(task_name)
    budget = get_budget(budget_name, task)
    task.check_available()
    cfg = resolve_config("synther", task_name, budget_name, overrides)
    SynthER.check_config(cfg)
    dataset = load_or_make_logs(task, LogsSpec.from_budget(task, budget), data_dir)
    real = transitions_from_trajectories(dataset.trajectories).flat()
    torch.manual_seed(seed)
    started = time.monotonic()
    diffusion = TransitionDiffusion(real.shape[1], DiffusionSettings.from_config(cfg), device)
    train_s = diffusion.fit(real)
    t0 = time.monotonic()
    synthetic = diffusion.sample(int(cfg["synthetic_size"]), dataset.obs_dim, dataset.act_dim)
    sample_s = time.monotonic() - t0
    checks = fidelity(synthetic.flat(), real, dataset.obs_dim, dataset.act_dim, np.random.default_rng(seed), int(cfg["fidelity_queries"]))
    return {"real": len(real), "dim": real.shape[1], "diffusion_steps": int(cfg["diffusion_steps"]), "synthetic": len(synthetic), "sample_steps": int(cfg["sample_steps"]),
            "train_s": train_s, "sample_s": sample_s, "cycle_s": time.monotonic() - started, **checks}


@register_benchmark("synther")
def run(
    console_print: Callable[..., Any] = print,
    task: str = "lift",
    budget: str = "quick",
    repeats: int = 1,
    data_dir: str | None = None,
    device: str = "cpu",
    threads: int | None = None,
    overrides: list[str] | None = None,
) -> list[dict[str, float]]:
    """Print one row per repeat: cycle cost (train, sample, total seconds) and fidelity; return them."""
    from harness.logs.cache import default_data_dir
    from harness.method_config import parse_overrides
    from harness.runner import resolve_device

    device = resolve_device(device)
    torch.set_num_threads(int(threads or os.environ.get("HARNESS_TORCH_THREADS", "1")))
    parsed = parse_overrides("synther", list(overrides or []))
    data = Path(data_dir) if data_dir else default_data_dir()
    rows = [cycle(task, budget, seed, data, device, parsed) for seed in range(int(repeats))]
    console_print(f"synther retrain + refill on {task} ({budget}, {torch.get_num_threads()} torch thread(s), {device})")
    console_print("seed | real | dim | diff. steps | synthetic | Heun steps | train s | sample s | cycle s | w1 | dyn_err | dyn_err_real")
    for seed, r in enumerate(rows):
        console_print(f"{seed} | {r['real']} | {r['dim']} | {r['diffusion_steps']} | {r['synthetic']} | {r['sample_steps']} | {r['train_s']:.1f} | {r['sample_s']:.1f} | {r['cycle_s']:.1f} | {r['w1']:.3f} | {r['dyn_err']:.3f} | {r['dyn_err_real']:.3f}")
    return rows
