"""The batched evaluator: an evaluation's episodes stepped in lock-step over a vector of envs.

The protocol is that of harness/protocol/evaluation.py (same seeds, same per-episode metrics, same
row); only the order of the work changes. The episodes run in waves of `num_envs`: every
sub-env of a wave is reset with its own evaluation seed (`reset(seed=[...])`), all are stepped
together with one batched `act` of the policy, and each episode ends at its own termination or
truncation. A finished episode's row is no longer read: whatever the vector env does with that
sub-env afterwards (gymnasium's default NEXT_STEP autoreset resets it on the next call, SAME_STEP
resets at once and puts the last step in `final_info`, which is read instead) never reaches the
metrics. Sub-envs without an episode in the last wave are stepped with zero actions and ignored.

The protocol's episode end at the first success (budget `end_on_success`, harness/protocol/episode_end.py)
is applied here, by the evaluator, not by wrapping the sub-envs: an episode's row ends at its
first success step (with the success credit on that step's reward) exactly as it ends at the
sub-env's own termination, so it holds for every vector alike, a task's own
(`Task.make_vector_env`, e.g. one GPU batch that cannot be wrapped per sub-env) included, and
the one-by-one evaluator applies the same rule in the same place (harness/protocol/evaluation.py). The
sub-env of a row ended so is, like any finished row's, stepped with zero actions until the wave
ends and never read again; the policy is not asked to act for it.

A policy joins in by defining `start_episodes(n) -> EpisodeBatch`: an object holding the state of
n fresh episodes (a DT's context and return-to-go per episode), with `act(obs, rows)` for the
observations of the episodes still running (`rows`, indices into 0..n-1, in increasing order)
and optionally `observe(rewards, rows)`. Policies without it are evaluated one episode at a
time on a single env, exactly as before.

The vector: the task's own (`Task.make_vector_env`, e.g. a GPU-simulated ManiSkill batch) if it
offers one, else gymnasium's SyncVectorEnv over `make_env` (eval workers = 1) or AsyncVectorEnv
(eval workers N > 1): the same sub-envs, each in its own subprocess, at most N of them stepping
at once (`max_concurrency=N`), so a run's evaluation uses N cores. The width is the same either
way: all of an evaluation's episodes, up to SYNC_WIDTH_CAP, balanced over the waves.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from harness.protocol.episode_end import EpisodeEnd
from harness.protocol.evaluation import HORIZON_ONLY, Policy, evaluate, summarise_episodes
from harness.run_profile import active, section

SYNC_WIDTH_CAP = 10  # sub-envs of one vector: 10 robosuite envs are ~1.3 GB


class EpisodeBatch(Protocol):
    def act(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray: ...


class BatchPolicy(Protocol):
    def start_episodes(self, n: int) -> EpisodeBatch: ...


class StatelessEpisodes:
    """`start_episodes` for a policy whose `act` keeps no per-episode state (its `reset()` does
    nothing): every row acts through the policy's own `act`, so the actions are exactly the
    one-by-one evaluator's; the gain is that the sub-envs step together (across eval workers)."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy

    def act(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return np.stack([np.asarray(self.policy.act(o), dtype=np.float32) for o in obs])


@dataclass
class EvalTimings:
    env_s: float = 0.0  # vector reset + step (the simulator, and for subprocesses the pipes)
    policy_s: float = 0.0  # the batched act
    episode_steps: int = 0  # env steps of real episodes
    vector_steps: int = 0  # calls of the vector's step

    def add(self, other: EvalTimings) -> None:
        self.env_s += other.env_s
        self.policy_s += other.policy_s
        self.episode_steps += other.episode_steps
        self.vector_steps += other.vector_steps


def is_batched(policy: object) -> bool:
    return callable(getattr(policy, "start_episodes", None))


def eval_width(episodes: int, cap: int = SYNC_WIDTH_CAP) -> int:
    """Sub-envs of the vector: all the episodes up to `cap`, balanced over the waves (23 episodes
    at cap 10: 3 waves of 8, not 10 + 10 + 3)."""
    waves = -(-episodes // cap)
    return max(1, -(-episodes // waves))


def _numpy(value: Any) -> np.ndarray:
    if hasattr(value, "cpu"):  # a torch tensor from a GPU-vectorised task
        value = value.cpu().numpy()
    return np.asarray(value)


def _step_info(infos: dict[str, Any], key: str, done: np.ndarray) -> np.ndarray:
    """infos[key] per sub-env; for sub-envs that just ended under SAME_STEP autoreset, the value
    of their last step (from final_info) instead of the reset's."""
    values = _numpy(infos[key]).copy()
    final = infos.get("final_info")
    if isinstance(final, dict) and key in final:
        ended = _numpy(infos.get("_final_info", done)).astype(bool) & done
        values[ended] = _numpy(final[key])[ended]
    return values


def run_wave(venv: gym.vector.VectorEnv, policy: BatchPolicy, seeds: list[int], timings: EvalTimings, episode_end: EpisodeEnd = HORIZON_ONLY) -> list[dict[str, float]]:
    """One wave: len(seeds) <= venv.num_envs episodes in lock-step; their metrics in seed order."""
    width, n = venv.num_envs, len(seeds)
    t = time.perf_counter()
    obs, info = venv.reset(seed=list(seeds) + [None] * (width - n))
    timings.env_s += time.perf_counter() - t
    obs = _numpy(obs)
    batch = policy.start_episodes(n)
    observe = getattr(batch, "observe", None)
    success_once = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    total = np.zeros(n, dtype=np.float64)
    length = np.zeros(n, dtype=np.int64)
    max_stage = _numpy(info["stage"])[:n].astype(np.int64) if "stage" in info else np.zeros(n, dtype=np.int64)
    actions = np.zeros((width, *venv.single_action_space.shape), dtype=np.float32)
    rows = np.arange(n)
    while len(rows):
        t = time.perf_counter()
        actions[rows] = np.clip(np.asarray(batch.act(obs[rows], rows), dtype=np.float32), -1.0, 1.0)
        t2 = time.perf_counter()
        obs, reward, terminated, truncated, infos = venv.step(actions)
        timings.policy_s += t2 - t
        timings.env_s += time.perf_counter() - t2
        timings.vector_steps += 1
        timings.episode_steps += len(rows)
        obs, reward = _numpy(obs), _numpy(reward).astype(np.float64)
        done = _numpy(terminated).astype(bool) | _numpy(truncated).astype(bool)
        step_success = _step_info(infos, "success", done).astype(bool)
        step_stage = _step_info(infos, "stage", done).astype(np.int64)
        if episode_end.end_on_success:  # the rows (= sub-envs 0..n-1) whose episode ends at this success
            ends = rows[episode_end.ends(step_success[rows])]
            reward[ends] += episode_end.credit(length[ends] + 1)
            done[ends] = True
        if observe is not None:
            observe(reward[rows], rows)
        total[rows] += reward[rows]
        length[rows] += 1
        success[rows] = step_success[rows]
        success_once[rows] |= step_success[rows]
        max_stage[rows] = np.maximum(max_stage[rows], step_stage[rows])
        actions[rows[done[rows]]] = 0.0
        rows = rows[~done[rows]]
    return [{"success_once": float(success_once[i]), "success_at_end": float(success[i]), "return": float(total[i]), "length": float(length[i]), "max_stage": float(max_stage[i])} for i in range(n)]


def run_episodes_batched(venv: gym.vector.VectorEnv, policy: BatchPolicy, seeds: list[int], episode_end: EpisodeEnd = HORIZON_ONLY) -> tuple[list[dict[str, float]], EvalTimings]:
    timings = EvalTimings()
    episodes: list[dict[str, float]] = []
    for start in range(0, len(seeds), venv.num_envs):
        episodes += run_wave(venv, policy, list(seeds[start : start + venv.num_envs]), timings, episode_end)
    return episodes, timings


def evaluate_batched(venv: gym.vector.VectorEnv, policy: BatchPolicy, seeds: list[int], episode_end: EpisodeEnd = HORIZON_ONLY) -> tuple[dict[str, float], EvalTimings]:
    """The metrics of harness.protocol.evaluation.evaluate, computed over the vector; and the time split."""
    episodes, timings = run_episodes_batched(venv, policy, seeds, episode_end)
    profile = active()
    if profile is not None:
        profile.add("eval_env", timings.env_s, timings.vector_steps)
        profile.add("eval_policy", timings.policy_s, timings.vector_steps)
    return summarise_episodes(episodes), timings


def start_method() -> str:
    """Subprocess start method of AsyncVectorEnv: fork on Linux (the parent has imported the
    simulator already, so a sub-env starts in milliseconds; it runs no torch), spawn elsewhere."""
    return "fork" if sys.platform.startswith("linux") else "spawn"


def make_eval_vector_env(task: Any, horizon: int, num_envs: int, workers: int, **env_options: Any) -> gym.vector.VectorEnv:
    """The task's own vector env if it offers one (e.g. ManiSkill's GPU batch, given the run's
    `env_options`: sim and render backend), else Sync/AsyncVectorEnv over its make_env."""
    own = task.make_vector_env(horizon, num_envs, **env_options)
    if own is not None:
        return own
    fns = [partial(task.make_env, horizon, **env_options) for _ in range(num_envs)]
    if workers <= 1:
        return gym.vector.SyncVectorEnv(fns)
    return gym.vector.AsyncVectorEnv(fns, context=start_method(), daemon=True, max_concurrency=workers)


class Evaluator:
    """The evaluation envs of one run, made on first use and kept: a vector for batched policies
    (`vector_factory(num_envs)`), a single env for the others (`env_factory()`); both evaluators
    end episodes by the run's `episode_end`."""

    def __init__(self, env_factory: Callable[[], gym.Env], vector_factory: Callable[[int], gym.vector.VectorEnv] | None = None, workers: int = 1, episode_end: EpisodeEnd = HORIZON_ONLY) -> None:
        self.episode_end = episode_end
        self.env_factory = env_factory
        self.vector_factory = vector_factory
        self.workers = max(1, int(workers))
        self.env: gym.Env | None = None
        self.venv: gym.vector.VectorEnv | None = None
        self.last_timings: EvalTimings | None = None

    def evaluate(self, policy: Policy, seeds: list[int]) -> dict[str, float]:
        if self.vector_factory is not None and is_batched(policy):
            if self.venv is None:
                with section("eval_other"):
                    self.venv = self.vector_factory(eval_width(len(seeds)))
            metrics, self.last_timings = evaluate_batched(self.venv, policy, seeds, self.episode_end)  # type: ignore[arg-type]
            return metrics
        if self.env is None:
            with section("eval_other"):
                self.env = self.env_factory()
        self.last_timings = None
        return evaluate(self.env, policy, seeds, self.episode_end)

    def close(self) -> None:
        for env in (self.venv, self.env):
            if env is not None:
                env.close()
        self.venv = self.env = None
