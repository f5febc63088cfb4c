"""Env throughput of the ManiSkill tasks: raw ManiSkill vs the harness adapter, per task and obs mode.

    harness bench maniskill_throughput [--set steps=300] [--set tasks=pick_cube,stack_cube] [--set modes=state,rgbd]
    python -m benchmarks.maniskill_throughput [--steps 300] [--tasks pick_cube,stack_cube] [--modes state,rgbd]   (the same)

Both sides step the same environment (same control mode, CPU simulation, render backend
"none" for state and "cpu" for rgbd) with the same uniform random actions for `--steps` steps,
resetting (seeded) every `--horizon` steps; construction and the first reset are not timed. The
adapter's extra work is the flattening of observations (and the RGB-D normalisation), the
Python-bool success and the stage label. Single process, single environment: the numbers are
per core, and other load on the machine shows up in them.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from rich.console import Console
from rich.table import Table

from harness.registry import get_task, register_benchmark

ASSET_FREE = ("pick_cube", "stack_cube", "peg_insertion", "rotate_valve")


def _time_steps(step, reset, action_dim: int, steps: int, horizon: int) -> float:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(steps, action_dim)).astype(np.float32)
    reset(0)
    start = time.perf_counter()
    for i in range(steps):
        if i and i % horizon == 0:
            reset(i)
        step(actions[i])
    return steps / (time.perf_counter() - start)


def raw_steps_per_s(task, mode: str, steps: int, horizon: int) -> float:
    from tasks.maniskill.env import import_maniskill

    import_maniskill()
    env = gym.make(
        task.env_id,
        obs_mode=mode,
        control_mode=task.control_mode,
        sim_backend="cpu",
        render_backend="cpu" if mode == "rgbd" else "none",
        max_episode_steps=horizon,
        **task.make_kwargs,
    )
    try:
        return _time_steps(lambda a: env.step(torch.from_numpy(a[None])), lambda s: env.reset(seed=s), env.action_space.shape[-1], steps, horizon)
    finally:
        env.close()


def adapter_steps_per_s(task, mode: str, steps: int, horizon: int) -> float:
    env = task.make_env(horizon, obs_mode=mode)
    try:
        return _time_steps(env.step, lambda s: env.reset(seed=s), env.action_space.shape[0], steps, horizon)
    finally:
        env.close()


def throughput_table(steps: int = 300, horizon: int = 50, tasks: str = ",".join(ASSET_FREE), modes: str = "state,rgbd") -> Table:
    torch.set_num_threads(1)
    table = Table(title=f"ManiSkill env throughput, steps/s (CPU sim, 1 env, {steps} random-action steps, reset every {horizon})")
    for col in ("task", "env id", "controller", "obs mode", "raw ManiSkill", "harness adapter", "adapter / raw"):
        table.add_column(col, justify="right")
    for name in str(tasks).split(","):
        task = get_task(name)
        task.check_available()
        for mode in str(modes).split(","):
            raw = raw_steps_per_s(task, mode, steps, horizon)
            adapter = adapter_steps_per_s(task, mode, steps, horizon)
            table.add_row(name, task.env_id, task.control_mode, mode, f"{raw:.0f}", f"{adapter:.0f}", f"{adapter / raw:.2f}")
    return table


@register_benchmark("maniskill_throughput")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> Table:
    """`harness bench maniskill_throughput [--set steps=300 --set tasks=pick_cube --set modes=state]`."""
    table = throughput_table(**kwargs)
    console_print(table)
    return table


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--horizon", type=int, default=50)
    parser.add_argument("--tasks", default=",".join(ASSET_FREE))
    parser.add_argument("--modes", default="state,rgbd")
    args = parser.parse_args(argv)
    Console(width=200).print(throughput_table(args.steps, args.horizon, args.tasks, args.modes))


if __name__ == "__main__":
    main()
