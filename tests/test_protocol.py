"""The budget protocol itself, checked with a scripted task and scripted methods whose every
number is known in advance (the toy and smoke runs score 0 everywhere, so final = max = mean
there and nothing about the headline could fail):

- the evaluator: success_once (success at any step) vs success_at_end, per episode;
- the reset seeds: evaluation episode i resets with eval_seed_base + i at every evaluation, for
  every run seed and method; training episode j of run seed s with 1000000·(s+1) + j; offline-log
  episode i of dataset seed d with 10000000 + 100000·d + i (README, "Budget protocol");
- the headline: the *final* evaluation's success_once, not the max or the mean;
- the budget: the training env refuses env step N + 1, and a run that uses fewer steps or skips
  an evaluation fails with the runner's message.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from harness import registry, runner
from harness.method_api import BudgetExhausted, Method, TrainContext
from harness.protocol.budget import get_budget
from harness.protocol.evaluation import evaluate, run_episode
from harness.protocol.spec import RunSpec
from harness.records.store import RunStore
from harness.runner import run_one
from harness.task_api import Task

SMOKE = get_budget("smoke")  # 80 online env steps, evaluations at 0, 40, 80 with 2 episodes, horizon 40
SUCCESS_STEPS = range(5, 10)  # the scripted env reports success at these steps only (never at the end)
EVENTS: list[tuple] = []  # ("reset", env, seed) and ("train", ctx: the run's TrainContext was made), in order


class ScriptedEnv(gym.Env):
    """Succeeds at steps 5-9 of an episode if the action's first component is positive; never
    at the last step. Records every reset seed in EVENTS."""

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.t = 0

    def get_state(self) -> np.ndarray:
        return np.array([self.t], dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        EVENTS.append(("reset", self, seed))
        self.t = 0
        return np.zeros(2, np.float32), {"success": False, "stage": 0}

    def step(self, action):
        self.t += 1
        success = self.t in SUCCESS_STEPS and float(np.asarray(action)[0]) > 0
        obs = np.array([self.t / self.horizon, float(success)], np.float32)
        return obs, float(success), False, self.t >= self.horizon, {"success": success, "stage": int(success)}


class PushPositive:
    def reset(self, env=None, rng=None) -> None:
        pass

    def act(self, obs, env=None):
        return np.ones(1, np.float32)


class PushNegative(PushPositive):
    def act(self, obs, env=None):
        return -np.ones(1, np.float32)


class ScriptedTask(Task):
    name = "scripted_protocol"
    suite = "toy"
    paper_name = "Scripted"
    stage_names = ("before", "success")
    default_horizon = 40

    def make_env(self, horizon: int, **options) -> gym.Env:
        return ScriptedEnv(horizon)

    def make_expert(self) -> PushPositive:
        return PushPositive()


class ScriptedMethod(Method):
    """Evaluations score 1, 1, 0 (the policy pushes positive until the second evaluation is
    recorded, then negative); trains on whole episodes until the budget is spent."""

    def train(self, ctx: TrainContext) -> None:
        policy = PushPositive()
        ctx.evaluate_if_due(policy)
        env = ctx.make_env()
        while ctx.online_steps_left > 0:
            self.episode(ctx, env)
            if ctx.evaluate_if_due(policy) is not None and ctx.evals_done == 2:
                policy = PushNegative()

    def episode(self, ctx: TrainContext, env: gym.Env) -> None:
        env.reset()
        for _ in range(min(ctx.task_info.horizon, ctx.online_steps_left)):
            env.step(np.zeros(1, np.float32))


class StepsPastTheBudget(ScriptedMethod):
    attempted = 0  # env steps this method asked for

    def train(self, ctx: TrainContext) -> None:
        type(self).attempted = 0
        super().train(ctx)
        env = ctx.make_env()
        env.reset()
        while True:  # one step too many, and more if the env lets it
            type(self).attempted += 1
            env.step(np.zeros(1, np.float32))

    def episode(self, ctx: TrainContext, env: gym.Env) -> None:
        env.reset()
        for _ in range(min(ctx.task_info.horizon, ctx.online_steps_left)):
            type(self).attempted += 1
            env.step(np.zeros(1, np.float32))


class StopsEarly(ScriptedMethod):
    def train(self, ctx: TrainContext) -> None:
        ctx.evaluate_if_due(PushPositive())
        self.episode(ctx, ctx.make_env())  # 40 of 80 env steps
        ctx.evaluate_if_due(PushPositive())


class SkipsTheFinalEvaluation(ScriptedMethod):
    def train(self, ctx: TrainContext) -> None:
        ctx.evaluate_if_due(PushPositive())
        env = ctx.make_env()
        while ctx.online_steps_left > 0:
            self.episode(ctx, env)
            if ctx.online_steps_left > 0:
                ctx.evaluate_if_due(PushPositive())


SCRIPTED = {"scripted": ScriptedMethod, "steps_past_the_budget": StepsPastTheBudget, "stops_early": StopsEarly, "skips_the_final_evaluation": SkipsTheFinalEvaluation}


@pytest.fixture(autouse=True)
def scripted_registry(monkeypatch):
    """The scripted task and methods, registered for one test only (scripted methods have no
    config file: their config is empty)."""
    registry.discover()
    monkeypatch.setitem(registry._TASKS, ScriptedTask.name, ScriptedTask)
    for name, cls in SCRIPTED.items():
        monkeypatch.setitem(registry._METHODS, name, cls)
    original = runner.resolve_config
    monkeypatch.setattr(runner, "resolve_config", lambda method, *rest: {} if method in SCRIPTED else original(method, *rest))
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    EVENTS.clear()


def _run(method, seed, tmp_path):
    return run_one(RunSpec(method, ScriptedTask.name, seed, "smoke"), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)


def _reset_seeds() -> dict[str, list[int | None]]:
    """Reset seeds by role: the offline logs' envs (reset before the run's TrainContext was made),
    the harness's evaluation env (made by its eval env factory) and the training env (the rest)."""
    train_at = next(i for i, e in enumerate(EVENTS) if e[0] == "train")
    ctx = EVENTS[train_at][1]
    seeds: dict[str, list[int | None]] = {"logs": [], "train": [], "eval": []}
    for i, event in enumerate(EVENTS):
        if event[0] == "reset":
            role = "logs" if i < train_at else "eval" if any(event[1] is env for env in ctx.eval_envs) else "train"
            seeds[role].append(event[2])
    return seeds


@pytest.fixture(autouse=True)
def _track_eval_envs(monkeypatch):
    """Remembers which envs the harness made for evaluation (TrainContext's eval env factories)."""
    original = TrainContext.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        EVENTS.append(("train", self))
        self.eval_envs = []
        evaluator = self._evaluator
        make, make_vector = evaluator.env_factory, evaluator.vector_factory

        def factory():
            env = make()
            self.eval_envs.append(env)
            return env

        def vector_factory(num_envs):
            venv = make_vector(num_envs)
            self.eval_envs.extend(venv.envs)  # the batched evaluator's sub-envs (SyncVectorEnv)
            return venv

        evaluator.env_factory = factory
        if make_vector is not None:
            evaluator.vector_factory = vector_factory

    monkeypatch.setattr(TrainContext, "__init__", init)


def test_an_episode_counts_success_at_any_step_and_at_the_last_step_separately():
    env = ScriptedEnv(40)
    episode = run_episode(env, PushPositive(), seed=7)
    assert episode == {"success_once": 1.0, "success_at_end": 0.0, "return": 5.0, "length": 40.0, "max_stage": 1.0}
    assert run_episode(env, PushNegative(), seed=7)["success_once"] == 0.0
    metrics = evaluate(env, PushPositive(), [1, 2, 3])
    assert metrics["success_once"] == 1.0 and metrics["success_at_end"] == 0.0 and metrics["episodes"] == 3.0
    assert [e[2] for e in EVENTS if e[0] == "reset"] == [7, 7, 1, 2, 3]


@pytest.mark.parametrize("seed", [0, 1])
def test_the_headline_is_the_final_evaluation_and_every_reset_seed_follows_the_protocol(seed, tmp_path):
    outcome = _run("scripted", seed, tmp_path)
    assert outcome.state == "done"
    evals = pd.read_csv(outcome.folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]
    assert list(evals["success_once"]) == [1.0, 1.0, 0.0]
    assert list(evals["success_at_end"]) == [0.0, 0.0, 0.0]
    assert list(evals["episodes"]) == [2, 2, 2]
    summary = outcome.summary
    assert summary["headline"] == "final_success_once"
    assert summary["final_success_once"] == 0.0  # the last evaluation: not the max (1) nor the mean (2/3)
    assert summary["mean_success_once_over_evals"] == pytest.approx(2 / 3)
    assert summary["final_success_at_end"] == 0.0 and summary["evaluations"] == 3
    seeds = _reset_seeds()
    assert seeds["eval"] == [100_000, 100_001] * 3  # eval_seed_base + i, at every evaluation, whatever the run seed
    assert seeds["train"] == [1_000_000 * (seed + 1) + j for j in range(2)]
    assert seeds["logs"] == [10_000_000 + 100_000 * SMOKE.dataset_seed + i for i in range(SMOKE.dataset_episodes)]


@pytest.mark.parametrize(("method", "seed"), [("bc", 1), ("dt", 2)])
def test_real_methods_get_the_same_evaluation_and_training_reset_seeds(method, seed, tmp_path):
    outcome = _run(method, seed, tmp_path)
    assert outcome.state == "done"
    seeds = _reset_seeds()
    assert seeds["eval"] == [100_000, 100_001] * 3
    assert seeds["train"] == [1_000_000 * (seed + 1) + j for j in range(2)]


@pytest.mark.parametrize("method", ["scripted", "dt"])  # one by one, and the batched evaluator (dt)
def test_the_final_evaluation_runs_final_eval_episodes_with_the_fixed_seeds(method, tmp_path, monkeypatch):
    import harness.protocol.budget as budget_module

    profiles = budget_module.load_budgets() | {"smoke": SMOKE.with_fields(final_eval_episodes=5)}
    monkeypatch.setattr(budget_module, "load_budgets", lambda text=None: profiles)
    outcome = _run(method, 0, tmp_path)
    assert outcome.state == "done"
    evals = pd.read_csv(outcome.folder / "eval.csv")
    assert list(evals["episodes"]) == [2, 2, 5]  # the earlier evaluations keep their count
    # eval_seed_base + i for every evaluation; the final's first two are every other evaluation's
    # (None: a padding sub-env of the batched evaluator's last wave, whose episode is never read)
    assert [s for s in _reset_seeds()["eval"] if s is not None] == [100_000, 100_001] * 2 + [100_000 + i for i in range(5)]
    if method == "scripted":
        assert list(evals["success_once"]) == [1.0, 1.0, 0.0]


def test_the_training_env_refuses_step_n_plus_1_and_the_run_fails_with_why(tmp_path):
    with pytest.raises(BudgetExhausted, match=f"online env-step budget {SMOKE.online_steps} is spent"):
        _run("steps_past_the_budget", 0, tmp_path)
    assert StepsPastTheBudget.attempted == SMOKE.online_steps + 1
    folder = RunStore(tmp_path / "results").folder(RunSpec("steps_past_the_budget", ScriptedTask.name, 0, "smoke"))
    status = folder.status()
    assert status["state"] == "failed"
    assert status["reason"] == f"BudgetExhausted: online env-step budget {SMOKE.online_steps} is spent"
    assert not folder.summary_file.exists()
    assert list(pd.read_csv(folder.csv("eval"))["env_steps"]) == [0, 40, 80]


@pytest.mark.parametrize(
    ("method", "message"),
    [
        ("stops_early", "method 'stops_early' used 40 of 80 online env steps"),
        ("skips_the_final_evaluation", "method 'skips_the_final_evaluation' ended with 1 of 3 evaluations not run"),
    ],
)
def test_a_run_that_uses_fewer_steps_or_skips_an_evaluation_fails(method, message, tmp_path):
    with pytest.raises(RuntimeError, match=message):
        _run(method, 0, tmp_path)
    folder = RunStore(tmp_path / "results").folder(RunSpec(method, ScriptedTask.name, 0, "smoke"))
    assert folder.status()["state"] == "failed" and folder.status()["reason"] == f"RuntimeError: {message}"
    assert not folder.summary_file.exists()
