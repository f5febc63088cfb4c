"""Agreement of a robosuite task's goal reward (tasks/robosuite/goals.py, HER's view) with
robosuite's own success check, on the task's shared offline logs (made if absent).

    harness bench goal_agreement --set task=block_stack [--set budget=quick] [--set episodes=10] [--set data_dir=DIR]
    python -m benchmarks.goal_agreement --task block_stack --budget quick --episodes 10   (the same)
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

from harness.logs.cache import LogsSpec, default_data_dir, load_or_make_logs
from harness.protocol.budget import get_budget
from harness.registry import get_task, register_benchmark
from tasks.robosuite.goals import GOAL_SPACES, measure_agreement


def goal_agreement(task: str, budget: str = "quick", episodes: int | None = None, data_dir: str | None = None, console_print: Callable[..., Any] = print) -> dict[str, Any]:
    """Print and return measure_agreement's row for `task` on the offline logs of `budget`."""
    adapter = get_task(task)
    spec = LogsSpec.from_budget(adapter, get_budget(budget), episodes=episodes)
    dataset = load_or_make_logs(adapter, spec, Path(data_dir) if data_dir else default_data_dir())
    env = adapter.make_env(spec.horizon)
    row = measure_agreement(task, dataset.trajectories, env)
    env.close()
    console_print(f"dataset {dataset.path}")
    for key, value in row.items():
        console_print(f"{key:27s} {value:.4f}" if isinstance(value, float) else f"{key:27s} {value}")
    return row


@register_benchmark("goal_agreement")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> dict[str, Any]:
    """`harness bench goal_agreement --set task=block_stack [--set budget=quick --set episodes=10]`."""
    return goal_agreement(console_print=console_print, **kwargs)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True, choices=sorted(GOAL_SPACES))
    parser.add_argument("--budget", default="quick", help="budget whose shared offline logs to use (made if absent)")
    parser.add_argument("--episodes", type=int, default=None, help="dataset episodes (default: the budget's)")
    parser.add_argument("--data-dir", default=None)
    args = parser.parse_args(argv)
    goal_agreement(args.task, args.budget, args.episodes, args.data_dir)


if __name__ == "__main__":
    main()
