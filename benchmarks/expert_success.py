"""Measure a task's scripted expert: success rate, mean return and episode lengths.

    python -m benchmarks.expert_success --task lift --episodes 20 [--noise 0.3] [--horizon H]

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
from dataclasses import dataclass

import numpy as np

from harness.errors import UserError
from harness.registry import get_task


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
        task = get_task(args.task)
        task.check_available()
    except UserError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    horizon = args.horizon or task.default_horizon
    env = task.make_env(horizon)
    expert = task.make_expert()
    start = time.perf_counter()
    results = []
    for i in range(args.episodes):
        result = run_episode(env, expert, args.seed + i, args.noise, horizon)
        results.append(result)
        if args.verbose:
            print(f"episode {i}: success_at_end={result.success_at_end} first_success={result.first_success} return={result.ret:.2f}")
    elapsed = time.perf_counter() - start
    env.close()
    firsts = [r.first_success for r in results if r.first_success is not None]
    steps = sum(r.length for r in results)
    print(f"task={task.name} episodes={len(results)} noise={args.noise} horizon={horizon} seeds={args.seed}..{args.seed + len(results) - 1}")
    print(f"success_at_end={np.mean([r.success_at_end for r in results]):.2f} success_once={np.mean([r.success_once for r in results]):.2f}")
    print(f"mean_return={np.mean([r.ret for r in results]):.2f} mean_episode_length={np.mean([r.length for r in results]):.1f}")
    if firsts:
        print(f"steps_to_first_success: mean={np.mean(firsts):.1f} max={max(firsts)}")
    print(f"env_steps_per_s={steps / elapsed:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
