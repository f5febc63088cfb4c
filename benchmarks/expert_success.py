"""Measure a task's scripted expert: success rate, mean return and episode lengths.

    harness bench expert --set task=lift [--set episodes=20] [--set noise=0.3] [--set horizon=H] [--set verbose=true]
    python -m benchmarks.expert_success --task lift --episodes 20 [--noise 0.3] [--horizon H]   (the same)

Episode i resets with seed `seed + i` and seeds the expert's (and the noise's) generator
with the same number. `--noise` adds Gaussian noise of that standard deviation to all seven
action components, clipped to [-1, 1], as the offline logs' "noisy" quality level does.
Episodes never terminate early, so every episode runs the full horizon; "steps to first
success" is reported separately (mean over the episodes that succeed at all).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.errors import UserError
from harness.registry import get_task, register_benchmark


@dataclass(frozen=True)
class EpisodeResult:
    success_at_end: bool
    success_once: bool
    ret: float
    length: int
    first_success: int | None


def run_episode(env, expert, seed: int, noise: float, horizon: int) -> EpisodeResult:
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    expert.reset(env, rng)
    ret, first, length = 0.0, None, 0
    for t in range(horizon):
        action = expert.act(obs, env)
        if noise > 0:
            action = np.clip(action + rng.normal(0.0, noise, size=action.shape), -1.0, 1.0)
        obs, reward, terminated, truncated, info = env.step(action)
        ret += float(reward)
        length = t + 1
        if info["success"] and first is None:
            first = length
        if terminated or truncated:
            break
    return EpisodeResult(bool(info["success"]), first is not None, ret, length, first)


def measure_expert(task: str, episodes: int = 20, noise: float = 0.0, horizon: int | None = None, seed: int = 0, verbose: bool = False, console_print: Callable[..., Any] = print) -> dict[str, Any]:
    """Run `episodes` episodes of `task`'s scripted expert, print the summary lines, return them as a dict."""
    adapter = get_task(task)
    adapter.check_available()
    horizon = horizon or adapter.default_horizon
    env = adapter.make_env(horizon)
    expert = adapter.make_expert()
    start = time.perf_counter()
    results = []
    for i in range(episodes):
        result = run_episode(env, expert, seed + i, noise, horizon)
        results.append(result)
        if verbose:
            console_print(f"episode {i}: success_at_end={result.success_at_end} first_success={result.first_success} return={result.ret:.2f}")
    elapsed = time.perf_counter() - start
    env.close()
    firsts = [r.first_success for r in results if r.first_success is not None]
    steps = sum(r.length for r in results)
    summary = {
        "task": adapter.name,
        "episodes": len(results),
        "success_at_end": float(np.mean([r.success_at_end for r in results])),
        "success_once": float(np.mean([r.success_once for r in results])),
        "mean_return": float(np.mean([r.ret for r in results])),
        "mean_episode_length": float(np.mean([r.length for r in results])),
        "env_steps_per_s": steps / elapsed,
    }
    console_print(f"task={adapter.name} episodes={len(results)} noise={noise} horizon={horizon} seeds={seed}..{seed + len(results) - 1}")
    console_print(f"success_at_end={summary['success_at_end']:.2f} success_once={summary['success_once']:.2f}")
    console_print(f"mean_return={summary['mean_return']:.2f} mean_episode_length={summary['mean_episode_length']:.1f}")
    if firsts:
        console_print(f"steps_to_first_success: mean={np.mean(firsts):.1f} max={max(firsts)}")
    console_print(f"env_steps_per_s={summary['env_steps_per_s']:.0f}")
    return summary


@register_benchmark("expert")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> dict[str, Any]:
    """`harness bench expert --set task=lift [--set episodes=20 --set noise=0.3 ...]`."""
    return measure_expert(console_print=console_print, **kwargs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.expert_success", description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--noise", type=float, default=0.0, help="Gaussian action-noise sigma (0.3 = the 'noisy' level)")
    parser.add_argument("--horizon", type=int, default=None, help="default: the task's default_horizon")
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the first episode")
    parser.add_argument("--verbose", action="store_true", help="print one line per episode")
    args = parser.parse_args(argv)
    try:
        measure_expert(args.task, args.episodes, args.noise, args.horizon, args.seed, args.verbose)
    except UserError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
