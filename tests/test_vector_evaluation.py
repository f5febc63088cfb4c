"""The batched evaluator gives today's evaluator's episodes, one by one, for a deterministic policy:
on every robosuite task at `smoke` (horizon 40) and on the toy task, in process (SyncVectorEnv)
and in subprocesses (AsyncVectorEnv); the DT's batched act matches its one-episode act."""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
import pytest

import tests.toy_task  # noqa: F401  (registers toy_reach)
from harness.protocol.budget import get_budget
from harness.protocol.evaluation import evaluate, run_episode
from harness.protocol.vector_evaluation import Evaluator, eval_width, make_eval_vector_env, run_episodes_batched
from harness.registry import get_task

ROBOSUITE_TASKS = ("lift", "block_stack", "nut_assembly", "door_open", "pick_place")
SMOKE = get_budget("smoke")
SEEDS = [SMOKE.eval_seed_base + i for i in range(3)]  # width 2: a full wave and a padded one


class ReactivePolicy:
    """Deterministic, with per-episode state: a fixed random map of the observation, the step
    count and the rewards received so far (the shape of a DT's return-to-go conditioning)."""

    def __init__(self, obs_dim: int, act_dim: int) -> None:
        rng = np.random.default_rng(0)
        self.w = rng.normal(size=(act_dim, obs_dim))
        self.c = rng.normal(size=(act_dim, 2))
        self.reset()

    def reset(self) -> None:
        self.t, self.reward_sum = 0, 0.0

    def observe(self, reward: float) -> None:
        self.reward_sum += reward

    def act(self, obs: np.ndarray) -> np.ndarray:
        a = np.tanh(self.w @ np.tanh(obs) + self.c @ np.array([self.t / 10.0, self.reward_sum]))
        self.t += 1
        return a.astype(np.float32)


class ReactiveEpisodes:
    def __init__(self, policy: ReactivePolicy, n: int) -> None:
        self.episodes = [ReactivePolicy.__new__(ReactivePolicy) for _ in range(n)]
        for e in self.episodes:
            e.w, e.c = policy.w, policy.c
            e.reset()

    def act(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return np.stack([self.episodes[r].act(o) for o, r in zip(obs, rows, strict=True)])

    def observe(self, rewards: np.ndarray, rows: np.ndarray) -> None:
        for reward, r in zip(rewards, rows, strict=True):
            self.episodes[r].observe(float(reward))


class BatchedReactivePolicy(ReactivePolicy):
    def start_episodes(self, n: int) -> ReactiveEpisodes:
        return ReactiveEpisodes(self, n)


def _one_by_one_and_batched(task_name: str, horizon: int, workers: int = 1) -> tuple[list[dict], list[dict]]:
    """The batched episodes over a vector of 2 sub-envs, then the same seeds one by one on a
    fresh env (in process: the vector's first sub-env, which saves building one)."""
    task = get_task(task_name)
    venv = make_eval_vector_env(task, horizon, 2, workers)
    env = venv.envs[0] if workers == 1 else task.make_env(horizon)
    try:
        obs_dim, act_dim = venv.single_observation_space.shape[0], venv.single_action_space.shape[0]
        new, timings = run_episodes_batched(venv, BatchedReactivePolicy(obs_dim, act_dim), SEEDS)
        old = [run_episode(env, ReactivePolicy(obs_dim, act_dim), s) for s in SEEDS]
    finally:
        env.close()
        venv.close()
    assert timings.episode_steps == sum(e["length"] for e in old)
    return old, new


@pytest.mark.skipif(os.environ.get("CI") != "true" and not __import__("importlib").util.find_spec("robosuite"), reason="robosuite not installed")
@pytest.mark.parametrize("task_name", ROBOSUITE_TASKS)
def test_batched_evaluation_is_episode_identical_on_every_robosuite_task(task_name):
    old, new = _one_by_one_and_batched(task_name, SMOKE.horizon)
    assert new == old  # every metric of every episode, exactly
    assert len({e["return"] for e in old}) > 1  # the seeds give different episodes


@pytest.mark.parametrize("workers", [1, 2])
def test_batched_evaluation_is_episode_identical_on_the_toy_task(workers):
    old, new = _one_by_one_and_batched("toy_reach", 30, workers)
    assert new == old
    assert len({e["return"] for e in old}) == len(SEEDS)


class SameStepToy(gym.vector.SyncVectorEnv):
    """A task-made vector env with SAME_STEP autoreset (the last step's info is in final_info)."""

    def __init__(self, horizon: int, n: int) -> None:
        task = get_task("toy_reach")
        super().__init__([lambda: task.make_env(horizon)] * n, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


def test_a_same_step_autoreset_vector_gives_the_same_episodes():
    env = get_task("toy_reach").make_env(30)
    old = [run_episode(env, ReactivePolicy(4, 2), s) for s in SEEDS]
    new, _ = run_episodes_batched(SameStepToy(30, 2), BatchedReactivePolicy(4, 2), SEEDS)
    assert new == old


def test_the_evaluator_sends_policies_without_a_batched_act_one_by_one():
    task = get_task("toy_reach")
    made = []

    def vector(num_envs):
        made.append(num_envs)
        return make_eval_vector_env(task, 30, num_envs, 1)

    evaluator = Evaluator(lambda: task.make_env(30), vector)
    plain = evaluator.evaluate(ReactivePolicy(4, 2), SEEDS)
    assert made == [] and evaluator.last_timings is None
    batched = evaluator.evaluate(BatchedReactivePolicy(4, 2), SEEDS)
    assert made == [3] and evaluator.last_timings.episode_steps == 90
    assert batched == plain == evaluate(task.make_env(30), ReactivePolicy(4, 2), SEEDS)
    evaluator.close()


def test_eval_width_balances_the_waves():
    assert eval_width(10) == 10 and eval_width(50) == 10 and eval_width(23) == 8 and eval_width(2) == 2 and eval_width(1) == 1


def test_the_dt_batched_act_matches_its_one_episode_act():
    import torch

    from harness.method_config import resolve_config
    from methods.dt.batched_policy import ROW_BY_ROW_STEPS
    from methods.dt.learner import DTLearner, shape_from_config
    from methods.dt.policy import DTPolicy
    from methods.obs_normalizer import ObsNormalizer

    torch.manual_seed(0)
    cfg = resolve_config("dt", "nut_assembly", "quick", [])  # H = 10, 64 wide: a context that fills
    horizon, n, obs_dim = 12, 3, 23  # 23 floats a step: episode rows of a batch are not 64-byte aligned
    normalizer = ObsNormalizer(np.zeros(obs_dim, dtype=np.float32), np.ones(obs_dim, dtype=np.float32))
    learner = DTLearner(shape_from_config(cfg, obs_dim, 2, horizon, None), cfg, normalizer, "cpu")
    rng = np.random.default_rng(1)
    obs = rng.normal(size=(horizon + 3, n, obs_dim)).astype(np.float32)  # past the horizon: the context shifts
    rewards = rng.normal(size=(horizon + 3, n))
    policy = DTPolicy(learner, target=5.0, horizon=horizon)
    batch = policy.start_episodes(n)
    rows = np.arange(n)
    single = np.zeros((horizon + 3, n, 2), dtype=np.float32)
    for e in range(n):
        policy.reset()
        for t in range(horizon + 3):
            single[t, e] = policy.act(obs[t, e])
            policy.observe(float(rewards[t, e]))
    for t in range(horizon + 3):
        live = rows if t < 5 else rows[1:]  # episode 0 ends early: the others carry on
        got = batch.act(obs[t, live], live)
        if t < ROW_BY_ROW_STEPS:
            np.testing.assert_array_equal(got, single[t, live])  # one forward per episode: the one-by-one kernels
        else:
            # one forward for all: bit for bit where torch's CPU kernels give a row the same bits
            # whatever the batch (AVX2 machines); within float32 rounding elsewhere (an AVX-512
            # Xeon here: up to 6e-8), as methods/dt/batched_policy.py says
            np.testing.assert_allclose(got, single[t, live], rtol=0, atol=1e-6)
        batch.observe(rewards[t, live], live)
    assert policy.rewards_observed == n * (horizon + 3) + 5 + 2 * (horizon + 3)
