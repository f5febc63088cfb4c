"""`harness bench exploration`: how far the DT's first online rollouts fall from its step-0
evaluation, for each exploration candidate, from the same pretrained weights.

    harness bench exploration --set task=nut_assembly --set budget=medium --set seeds=0-4 --set episodes=5

Per seed it pretrains `dt` exactly as `harness run --method dt` does (same config, logs, offline
updates and step-0 evaluation; the run folder under `cache`, default results/bench/exploration,
keeps the checkpoint, so a second call skips the pretraining), then rolls out `episodes` episodes
of every candidate in `candidates` (names of CANDIDATES, comma-separated; default all) from those
weights, with the reset seeds of the run's first training episodes. No update happens between
the episodes (in a run the first rollout is exactly this; later ones follow a few updates more).

Printed per candidate: the rollouts' mean return and success (over seeds × episodes), their
return over the step-0 evaluation's (the mean over seeds of each seed's ratio: the issue's
"exploration gap"; 1 means the rollouts look like the evaluated policy), and the per-seed ratios.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rich.table import Table

from harness.logs.cache import default_data_dir
from harness.method_api import TRAIN_RESET_SEED_BASE, TaskInfo, TrainContext
from harness.method_config import resolve_config
from harness.protocol.budget import get_budget
from harness.protocol.spec import RunSpec, parse_seeds
from harness.protocol.vector_evaluation import make_eval_vector_env
from harness.records.store import RunStore
from harness.registry import get_task, register_benchmark
from harness.runner import load_run_dataset

ARM = [1.0] * 6 + [0.0]  # robosuite / ManiSkill OSC: 6 arm dimensions, then the gripper

# name -> the method-config settings of the rollouts (the DT's own defaults for the rest)
CANDIDATES: dict[str, dict[str, Any]] = {
    "head_sigma_target_1.5": {"rollout_noise": "policy", "rollout_target_mult": 1.5},  # the settings before this benchmark
    "head_sigma": {"rollout_noise": "policy"},
    "deterministic": {"rollout_noise_std": 0.0},
    "deterministic_target_1.2": {"rollout_noise_std": 0.0, "rollout_target_mult": 1.2},
    "sigma_0.09": {"rollout_noise_std": 0.09},
    "sigma_0.03": {"rollout_noise_std": 0.03},
    "sigma_0.05_arm": {"rollout_noise_std_per_dim": [0.05 * d for d in ARM]},
    "sigma_0.1_arm_rho_0.9": {"rollout_noise_std_per_dim": [0.1 * d for d in ARM], "rollout_noise_correlation": 0.9},
}


def pretrained(task_name: str, budget_name: str, seed: int, cache: Path, data_dir: Path | None) -> tuple[Any, TrainContext, dict[str, float]]:
    """The `dt` run's DTTraining after offline pretraining and its step-0 evaluation row."""
    from methods.dt.sampling.sampler_api import ExperienceSampler
    from methods.dt.sampling.uniform import UniformSampler
    from methods.dt.training import DTTraining, evaluate

    spec = RunSpec("dt", task_name, seed, budget_name)
    task = get_task(task_name)
    budget = get_budget(budget_name, task)
    task.check_available()
    config = resolve_config("dt", task_name, budget_name, ())
    horizon = budget.horizon_for(task.name, task.default_horizon)
    dataset = load_run_dataset(task, budget, data_dir, None)
    info = TaskInfo(task.name, task.suite, tuple(task.stage_names), horizon, dataset.obs_dim, dataset.act_dim, task.image_shape, task.max_step_reward)
    folder = RunStore(cache).folder(spec)
    folder.path.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(seed)
    ctx = TrainContext(
        spec=spec, config=config, budget=budget, task_info=info, dataset=dataset, folder=folder,
        env_factory=lambda: task.make_env(horizon), eval_env_factory=lambda: task.make_env(horizon),
        eval_vector_factory=lambda n: make_eval_vector_env(task, horizon, n, 1), checkpoint_every_s=1e9,
    )  # fmt: skip
    run = DTTraining(ctx, UniformSampler, ExperienceSampler)
    run.restore()
    if ctx.evals_done == 0:
        run.pretrain_offline()
        evaluate(ctx, run.eval_policy)
        ctx.save_checkpoint(run.state())
    import pandas as pd

    row = pd.read_csv(folder.csv("eval")).iloc[0].to_dict()
    return run, ctx, row


def rollouts(run: Any, ctx: TrainContext, settings: dict[str, Any], episodes: int) -> list[tuple[float, bool]]:
    """`episodes` rollouts of the candidate from the pretrained weights: (return, success_once) each."""
    from methods.dt.acting import play_episode
    from methods.dt.exploration import RolloutExploration
    from methods.dt.policy import DTPolicy, target_return
    from methods.dt.sampling.sampler_api import seed_sequence

    cfg = ctx.config | settings
    info = ctx.task_info
    exploration = RolloutExploration(cfg, info.act_dim, seed_sequence(ctx.spec.seed, "exploration"))
    policy = DTPolicy(run.learner, target_return(run.g_star, float(cfg["rollout_target_mult"]), info.max_return), info.horizon, exploration=exploration)
    env = ctx._env_factory()
    torch.manual_seed(ctx.spec.seed)  # the `policy` noise draws from torch's generator
    try:
        episodes_played = [play_episode(env, policy, reset_seed=TRAIN_RESET_SEED_BASE * (ctx.spec.seed + 1) + j) for j in range(episodes)]
    finally:
        env.close()
    return [(traj.episode_return, bool(traj.success_once)) for traj in episodes_played]


def exploration_table(task: str = "nut_assembly", budget: str = "medium", seeds: str = "0-2", episodes: int = 5, candidates: str = "", cache: str = "results/bench/exploration") -> Table:
    torch.set_num_threads(int(os.environ.get("HARNESS_TORCH_THREADS", "1")))
    names = [c for c in str(candidates).split(",") if c] or list(CANDIDATES)
    unknown = [n for n in names if n not in CANDIDATES]
    if unknown:
        from harness.errors import UserError

        raise UserError(f"--set candidates: unknown {', '.join(unknown)} (valid: {', '.join(CANDIDATES)})")
    data_dir = Path(os.environ["HARNESS_DATA_DIR"]) if os.environ.get("HARNESS_DATA_DIR") else default_data_dir()
    results: dict[str, list[tuple[int, float, list[tuple[float, bool]]]]] = {n: [] for n in names}
    evals = []
    for seed in parse_seeds(str(seeds)):
        run, ctx, row = pretrained(task, budget, seed, Path(cache), data_dir)
        evals.append((seed, float(row["return"]), float(row["success_once"])))
        for name in names:
            results[name].append((seed, float(row["return"]), rollouts(run, ctx, CANDIDATES[name], int(episodes))))
        ctx.close()
    table = Table(title=f"exploration gap: {task}, {budget}, seeds {seeds}, first {episodes} rollouts from the pretrained dt")
    for column in ("candidate", "return", "success", "return / step-0 eval", "per seed"):
        table.add_column(column)
    step0 = ", ".join(f"s{s}: {r:.1f} ({100 * p:.0f} %)" for s, r, p in evals)
    table.add_row("step-0 evaluation", f"{np.mean([r for _, r, _ in evals]):.1f}", f"{100 * np.mean([p for *_, p in evals]):.0f} %", "1", step0)
    for name in names:
        per_seed = [(s, np.mean([r for r, _ in eps]) / ev if ev else float("nan")) for s, ev, eps in results[name]]
        returns = [r for *_, eps in results[name] for r, _ in eps]
        wins = [w for *_, eps in results[name] for _, w in eps]
        table.add_row(name, f"{np.mean(returns):.1f}", f"{100 * np.mean(wins):.0f} %", f"{np.mean([q for _, q in per_seed]):.2f}", ", ".join(f"s{s}: {q:.2f}" for s, q in per_seed))
    return table


@register_benchmark("exploration")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> Table:
    """`harness bench exploration [--set task=nut_assembly --set budget=medium --set seeds=0-2 --set episodes=5 --set candidates=a,b]`."""
    table = exploration_table(**kwargs)
    console_print(table)
    return table
