"""`harness bench eval`: what one evaluation costs, one episode at a time vs batched, in process
vs in subprocesses, against the raw simulator step time of the same steps.

    harness bench eval --set task=nut_assembly --set episodes=10 --set eval_workers=1,2

The policy is the budget's DT (the e2dt config of `budget`; an untrained model acts like a
trained one as far as time goes), deterministic, with the evaluation's target return. The same
`episodes` evaluation seeds run

- `one by one`: today's evaluator (harness.protocol.evaluation.evaluate), one forward per env step; the
  time inside env.step there is the *raw simulator step time* of these steps;
- `batched, N eval worker(s)` for each N of `eval_workers`: the batched evaluator over the vector
  the harness would build (N = 1: SyncVectorEnv; N > 1: AsyncVectorEnv, one subprocess per
  sub-env, at most N stepping at once).

Each mode's vector is built before its clock starts (as in a run, where it is built once and
kept). Printed: wall time, ms per env step (wall / episode steps), the batched wall per step
over the raw step time (target ≤ 1.2 at 1 worker), each mode's wall over the 1-worker batched
wall (target ≤ 0.6 at 2 workers on an idle 2-core machine), and whether every episode's
metrics equal those of the one-by-one run. Other load on the machine shows in every number;
the ratios are measured within one process run.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from rich.table import Table

from harness.method_config import resolve_config
from harness.protocol.budget import get_budget
from harness.protocol.evaluation import run_episode
from harness.protocol.vector_evaluation import eval_width, make_eval_vector_env, run_episodes_batched
from harness.registry import get_task, register_benchmark
from harness.run_profile import profiling


def _dt_policy(task_name: str, budget_name: str, obs_dim: int, act_dim: int, horizon: int) -> Any:
    from methods.dt.learner import DTLearner, shape_from_config
    from methods.dt.policy import DTPolicy
    from methods.obs_normalizer import ObsNormalizer

    torch.manual_seed(0)
    cfg = resolve_config("e2dt", task_name, budget_name, [])
    normalizer = ObsNormalizer(np.zeros(obs_dim, dtype=np.float32), np.ones(obs_dim, dtype=np.float32))
    learner = DTLearner(shape_from_config(cfg, obs_dim, act_dim, horizon, None), cfg, normalizer, "cpu")
    return DTPolicy(learner, target=1.0, horizon=horizon)


def eval_table(task: str = "nut_assembly", episodes: int = 10, eval_workers: Any = "1,2", budget: str = "quick", horizon: int | None = None) -> Table:
    torch.set_num_threads(int(os.environ.get("HARNESS_TORCH_THREADS", "1")))
    task_obj = get_task(task)
    task_obj.check_available()
    horizon = int(horizon or get_budget(budget, task_obj).horizon_for(task_obj.name, task_obj.default_horizon))
    seeds = [get_budget(budget).eval_seed_base + i for i in range(int(episodes))]
    workers_list = [int(w) for w in str(eval_workers).split(",")]

    env = task_obj.make_env(horizon)
    policy = _dt_policy(task, budget, env.observation_space.shape[0], env.action_space.shape[0], horizon)
    raw_step_s = 0.0
    step = env.step

    def timed_step(action: np.ndarray) -> Any:
        nonlocal raw_step_s
        t = time.perf_counter()
        out = step(action)
        raw_step_s += time.perf_counter() - t
        return out

    env.step = timed_step  # type: ignore[method-assign]
    start = time.perf_counter()
    reference = [run_episode(env, policy, s) for s in seeds]
    one_by_one_s = time.perf_counter() - start
    env.close()
    steps = int(sum(e["length"] for e in reference))
    raw_ms = 1000 * raw_step_s / steps

    table = Table(title=f"evaluation of {len(seeds)} {task} episodes ({steps} env steps, horizon {horizon}), DT of the {budget} e2dt config; {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    for col in ("mode", "sub-envs", "wall s", "ms / env step", "policy ms / env step", "÷ raw step", "÷ batched 1 worker", "episodes identical"):
        table.add_column(col, justify="left" if col == "mode" else "right", no_wrap=col == "mode")
    table.add_row("raw simulator (env.step, one by one)", "1", f"{raw_step_s:.1f}", f"{raw_ms:.2f}", "", "1.00", "", "")
    table.add_row(
        "one by one (the evaluator before)",
        "1",
        f"{one_by_one_s:.1f}",
        f"{1000 * one_by_one_s / steps:.2f}",
        f"{1000 * (one_by_one_s - raw_step_s) / steps:.2f}",
        f"{one_by_one_s / raw_step_s:.2f}",
        "",
        "yes",
    )
    base: float | None = None
    for workers in workers_list:
        venv = make_eval_vector_env(task_obj, horizon, eval_width(len(seeds)), workers)
        try:
            with profiling(False):
                start = time.perf_counter()
                batched, timings = run_episodes_batched(venv, policy, seeds)
                wall = time.perf_counter() - start
        finally:
            venv.close()
        base = wall if base is None and workers == 1 else base
        table.add_row(
            f"batched, {workers} eval worker(s)", str(venv.num_envs), f"{wall:.1f}", f"{1000 * wall / steps:.2f}", f"{1000 * timings.policy_s / steps:.2f}",
            f"{1000 * wall / steps / raw_ms:.2f}", f"{wall / base:.2f}" if base else "", "yes" if batched == reference else "NO",
        )  # fmt: skip
    return table


@register_benchmark("eval")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> Table:
    """`harness bench eval [--set task=nut_assembly --set episodes=10 --set eval_workers=1,2 --set budget=quick]`."""
    table = eval_table(**kwargs)
    console_print(table)
    return table
