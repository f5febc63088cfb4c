"""What a method sees of a run: `Method.train(ctx)` with a TrainContext.

A method reaches the task only through the gymnasium API (`ctx.make_env()`), `info["success"]`,
`info["stage"]`, the shared offline logs (`ctx.dataset`) and `ctx.task_info`. The harness owns
the budget (the training env refuses steps past `online_steps`), the evaluation schedule, the
records and the checkpoint bundle.

A method's training loop, in outline:

    state = ctx.load_checkpoint()           # None on a fresh run; restore from it otherwise
    ...offline pretraining, calling ctx.report_offline(step) and saving checkpoints...
    ctx.evaluate_if_due(policy)             # the evaluation at env step 0
    env = ctx.make_env()
    while ctx.online_steps_left > 0:
        ...one episode, at most ctx.online_steps_left steps...
        ctx.evaluate_if_due(policy)
        if ctx.checkpoint_due(): ctx.save_checkpoint(state)   # between episodes only
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import gymnasium as gym
import numpy as np

from harness.dataset import OfflineDataset
from harness.primitive_view import PrimitiveView
from harness.protocol.budget import Budget
from harness.protocol.episode_end import EpisodeEnd
from harness.protocol.evaluation import Policy
from harness.protocol.rng_state import capture_rng_state, restore_rng_state
from harness.protocol.spec import RunSpec
from harness.protocol.vector_evaluation import Evaluator
from harness.records.csv_log import CsvLog
from harness.records.store import RunFolder
from harness.records.tensorboard_log import ScalarWriter
from harness.run_profile import section

TRAIN_RESET_SEED_BASE = 1_000_000  # training episode j of run seed s resets with base * (s + 1) + j


class BudgetExhausted(RuntimeError):
    """A method stepped the training env past the online env-step budget."""


@dataclass(frozen=True)
class TaskInfo:
    name: str
    suite: str
    stage_names: tuple[str, ...]
    horizon: int
    obs_dim: int
    act_dim: int
    image_shape: tuple[int, int, int] | None = None  # image observations: (C, H, W), the tail of the flat vector
    max_step_reward: float | None = None  # the task's per-step reward bound (Task.max_step_reward), None: unknown

    @property
    def max_return(self) -> float | None:
        """The largest return an episode of `horizon` steps can attain, or None where unknown."""
        return None if self.max_step_reward is None else float(self.max_step_reward) * self.horizon


class CountingEnv(gym.Wrapper):
    """The training env: counts online env steps, enforces the budget, seeds resets, and ends
    episodes as the protocol does (harness/protocol/episode_end.py): with the budget's `end_on_success`,
    the first step with info["success"] returns terminated=True (its reward with the budget's
    success credit), and a step after it before reset() raises RuntimeError."""

    def __init__(self, env: gym.Env, ctx: TrainContext) -> None:
        super().__init__(env)
        self._ctx = ctx
        self._episode_steps = 0  # steps of the current episode (the success credit's t)
        self._ended_on_success = False

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        if seed is None:
            seed = TRAIN_RESET_SEED_BASE * (self._ctx.spec.seed + 1) + self._ctx.train_episodes
            self._ctx.train_episodes += 1
        self._episode_steps, self._ended_on_success = 0, False
        with section("online_env"):
            return self.env.reset(seed=seed, options=options)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self._ended_on_success:
            raise RuntimeError("the episode ended at its first success (budget end_on_success): reset() the env before the next step")
        if self._ctx.env_steps >= self._ctx.budget.online_steps:
            raise BudgetExhausted(f"online env-step budget {self._ctx.budget.online_steps} is spent")
        self._ctx.env_steps += 1
        self._episode_steps += 1
        with section("online_env"):
            obs, reward, terminated, truncated, info = self.env.step(action)
        end = self._ctx.episode_end
        if end.ends(info["success"]):
            reward, terminated, self._ended_on_success = float(reward) + end.credit(self._episode_steps), True, True
        self._ctx.on_env_step()
        return obs, reward, terminated, truncated, info


class TrainContext:
    def __init__(
        self,
        spec: RunSpec,
        config: dict[str, Any],
        budget: Budget,
        task_info: TaskInfo,
        dataset: OfflineDataset,
        folder: RunFolder,
        env_factory: Callable[[], gym.Env],
        eval_env_factory: Callable[[], gym.Env],
        device: str = "cpu",
        on_progress: Callable[[TrainContext], None] | None = None,
        goal_view: Callable[[gym.Env], gym.Env] | None = None,
        primitive_view: Callable[[gym.Env], PrimitiveView] | None = None,
        checkpoint_every_s: float = 60.0,
        eval_vector_factory: Callable[[int], gym.vector.VectorEnv] | None = None,
        eval_workers: int = 1,
    ) -> None:
        self.spec = spec
        self.config = config
        self.budget = budget
        self.task_info = task_info
        self.dataset = dataset
        self.folder = folder
        self.device = device
        self._env_factory = env_factory
        # the budget's episode end, the same in the training env and in both evaluators
        self.episode_end = EpisodeEnd.from_budget(budget, task_info.horizon, task_info.max_step_reward)
        # batched policies are evaluated over eval_vector_factory(num_envs), others one by one
        self._evaluator = Evaluator(eval_env_factory, eval_vector_factory, eval_workers, self.episode_end)
        self._on_progress = on_progress
        self._goal_view = goal_view
        self._primitive_view = primitive_view
        self.checkpoint_every_s = checkpoint_every_s
        # harness state, saved in every checkpoint
        self.env_steps = 0
        self.train_episodes = 0
        self.offline_step = 0
        self.evals_done = 0
        self.wall_before = 0.0
        self._t0 = time.monotonic()
        self._last_checkpoint = time.monotonic()
        self.logs = {name: CsvLog(folder.csv(name)) for name in ("eval", "train", "selection", "variants")}
        self.tensorboard = ScalarWriter(folder.path)  # every record row also as TensorBoard scalars

    # budget and schedule
    @property
    def online_steps_left(self) -> int:
        return self.budget.online_steps - self.env_steps

    @property
    def wall_s(self) -> float:
        return self.wall_before + time.monotonic() - self._t0

    def make_env(self) -> CountingEnv:
        return CountingEnv(self._env_factory(), self)

    def goal_env(self, env: gym.Env) -> gym.Env:
        """The task's goal-conditioned view of `env` (HER-style methods)."""
        if self._goal_view is None:
            raise NotImplementedError(f"task {self.task_info.name!r} offers no goal-conditioned view")
        return self._goal_view(env)

    def primitive_view(self, env: gym.Env) -> PrimitiveView:
        """The task's primitive view of `env` (primitive-based methods, harness/primitive_view.py)."""
        if self._primitive_view is None:
            raise NotImplementedError(f"task {self.task_info.name!r} offers no primitive view")
        return self._primitive_view(env)

    def eval_due(self) -> bool:
        points = self.budget.eval_points()
        return self.evals_done < len(points) and self.env_steps >= points[self.evals_done]

    def evaluate_if_due(self, policy: Policy) -> dict[str, float] | None:
        """Run the protocol's evaluation if an eval point has been reached; record one row.

        If one episode crossed several eval points, one evaluation is recorded at the last of them.
        The last evaluation (the headline's) runs the budget's final_episodes episodes, the others
        eval_episodes; all reset with the seeds eval_seed_base + i.
        """
        if not self.eval_due():
            return None
        points = self.budget.eval_points()
        while self.evals_done + 1 < len(points) and self.env_steps >= points[self.evals_done + 1]:
            self.evals_done += 1
        final = self.evals_done == len(points) - 1  # the headline's evaluation: budget.final_episodes episodes
        metrics, eval_wall_s = self._protocol_evaluation(policy, final)
        row = {
            "env_steps": points[self.evals_done],
            "env_steps_actual": self.env_steps,
            "phase": "offline" if self.env_steps == 0 else "online",
            "success_once": metrics["success_once"],
            "success_at_end": metrics["success_at_end"],
            "return": metrics["return"],
            "return_std": metrics["return_std"],
            "length": metrics["length"],
            "max_stage": metrics["max_stage"],
            "episodes": int(metrics["episodes"]),
            "eval_wall_s": eval_wall_s,
            "wall_s": round(self.wall_s, 3),
        }
        with section("records"):
            self.logs["eval"].append(row)
            self.tensorboard.write_row("eval", row, step=row["env_steps"])
        self.evals_done += 1
        self.log(f"eval @ {row['env_steps']} env steps: success_once={row['success_once']:.2f} return={row['return']:.2f}")
        self._progress()
        return row

    def evaluate_variant(self, name: str, policy: Policy, **extra: float) -> dict[str, Any]:
        """Evaluate another deployable policy of the method (e.g. a distilled one) with the protocol's
        evaluator and seeds (eval_episodes of them), outside the schedule; one variants.csv row (`extra`: the method's numbers
        about it). summary.json's `variants` holds each name's last row; the headline stays eval.csv's."""
        metrics, eval_wall_s = self._protocol_evaluation(policy)
        row = {"variant": name, "env_steps": self.env_steps} | {k: metrics[k] for k in ("success_once", "success_at_end", "return", "return_std", "length", "max_stage")}
        row |= {"episodes": int(metrics["episodes"])} | extra | {"eval_wall_s": eval_wall_s, "wall_s": round(self.wall_s, 3)}
        with section("records"):
            self.logs["variants"].append(row)
            self.tensorboard.write_row(f"variants/{name}", {k: v for k, v in row.items() if k != "variant"}, step=self.offline_step + self.env_steps)
        self.log(f"variant {name} eval @ {self.env_steps} env steps: success_once={row['success_once']:.2f} return={row['return']:.2f}")
        return row

    def _protocol_evaluation(self, policy: Policy, final: bool = False) -> tuple[dict[str, float], float]:
        started = time.monotonic()
        with section("eval_other"):
            metrics = self._evaluator.evaluate(policy, self.budget.eval_seeds(final))
        return metrics, round(time.monotonic() - started, 3)

    # records
    def log_train(self, **row: Any) -> None:
        self._record("train", {"env_steps": self.env_steps, "wall_s": round(self.wall_s, 3)} | row)

    def log_selection(self, **row: Any) -> None:
        self._record("selection", {"env_steps": self.env_steps, "wall_s": round(self.wall_s, 3)} | row)

    def _record(self, name: str, row: dict[str, Any]) -> None:
        """A train/selection row: into its CSV, and into TensorBoard at the run's progress."""
        with section("records"):
            self.logs[name].append(row)
            progress = self.offline_step + self.env_steps
            self.tensorboard.write_row(name, row, step=progress)
            self.tensorboard.write({"time/wall_s": self.wall_s, "time/env_steps": float(self.env_steps)}, step=progress)

    def log(self, message: str) -> None:
        stamp = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        with section("records"), self.folder.log_file.open("a") as handle:
            handle.write(f"{stamp} {message}\n")

    # progress
    def report_offline(self, step: int) -> None:
        """Call during offline pretraining with the number of gradient steps done."""
        self.offline_step = step
        self._progress()

    def on_env_step(self) -> None:
        self._progress()

    def _progress(self) -> None:
        if self._on_progress is not None:
            self._on_progress(self)

    # checkpoints
    def checkpoint_due(self) -> bool:
        return time.monotonic() - self._last_checkpoint >= self.checkpoint_every_s

    def save_checkpoint(self, method_state: dict[str, Any]) -> None:
        """Save the method's state with the harness's (counters, RNGs, log row counts).
        Call between episodes: a resumed run starts a fresh episode."""
        harness_state = {
            "env_steps": self.env_steps,
            "train_episodes": self.train_episodes,
            "offline_step": self.offline_step,
            "evals_done": self.evals_done,
            "wall_s": self.wall_s,
            "log_rows": {name: log.rows for name, log in self.logs.items()},
            "rng": capture_rng_state(),
        }
        with section("checkpoints"):
            self.folder.save_checkpoint({"harness": harness_state, "method": method_state})
        self._last_checkpoint = time.monotonic()
        self.log(f"checkpoint at offline step {self.offline_step}, env step {self.env_steps}")

    def load_checkpoint(self) -> dict[str, Any] | None:
        """The method's saved state (and the harness's, restored in place), or None."""
        bundle = self.folder.load_checkpoint()
        if bundle is None:
            return None
        state = bundle["harness"]
        self.env_steps = state["env_steps"]
        self.train_episodes = state["train_episodes"]
        self.offline_step = state["offline_step"]
        self.evals_done = state["evals_done"]
        self.wall_before = state["wall_s"]
        self._t0 = time.monotonic()
        for name, rows in state["log_rows"].items():
            self.logs[name].truncate(rows)
        restore_rng_state(state["rng"])
        self.log(f"resumed from checkpoint at offline step {self.offline_step}, env step {self.env_steps}")
        return bundle["method"]

    def close(self) -> None:
        self.tensorboard.close()
        self._evaluator.close()


class Method:
    """Base class of registered methods: subclasses implement train(ctx)."""

    # optional task views the method cannot run without (harness.task_api.offers_view), checked
    # before any file is written
    required_task_views: tuple[str, ...] = ()

    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        """Raise harness.errors.UserError for a bad resolved config (before any file is written)."""
        return None

    def train(self, ctx: TrainContext) -> None:
        raise NotImplementedError
