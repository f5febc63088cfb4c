"""The protocol's episode end (budget fields end_on_success and success_credit), on a scripted task
whose every number is known in advance:

- with end_on_success an episode ends at its first success step (terminated there, no step after
  it) in the training env, in the one-by-one evaluator and in the batched one (over the harness's
  vector and over a task's own vector env);
- success_once is the same with and without it; success_at_end then equals success_once;
- success_credit remaining adds exactly max_step_reward * (horizon - t) to that step's reward;
- the offline logs a run loads are cut after their first success (with the credit), while the
  cached file is the same for both settings and left as it was;
- bad values are one-line UserErrors (exit 2 from the CLI), before any file is written.
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import harness.protocol.budget
from harness import registry, runner
from harness.cli import main
from harness.errors import UserError
from harness.logs.cache import LogsSpec
from harness.method_api import Method, TrainContext
from harness.protocol.budget import get_budget, load_budgets
from harness.protocol.episode_end import EpisodeEnd
from harness.protocol.evaluation import evaluate
from harness.protocol.spec import RunSpec
from harness.protocol.vector_evaluation import StatelessEpisodes, evaluate_batched, make_eval_vector_env
from harness.runner import load_run_dataset, run_one
from harness.task_api import Task

SMOKE = get_budget("smoke")  # horizon 40; 80 online env steps; evaluations at 0, 40, 80 with 2 episodes (seeds 100000, 100001)
H = SMOKE.horizon
FIRST_SUCCESS = 5  # the scripted env succeeds at steps 5-9 of an episode, for even reset seeds only
STEP_REWARD, SUCCESS_REWARD, MAX_STEP_REWARD = 0.25, 1.0, 1.0
ENV_STEPS: list[tuple[int | None, int]] = []  # (reset seed, step of its episode) for every step of every scripted env
TRAIN_STEPS: list[dict] = []  # the scripted method's training steps, as its env returned them
EVAL_SEEDS = [100_000, 100_001, 100_002, 100_003]


class ScriptedEnv(gym.Env):
    """Reward 0.25 a step, 1.0 at a success; success at steps 5-9 while the action's first
    component is positive, for even reset seeds; never at the last step (H = 40)."""

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.t, self.seed_, self.can_succeed = 0, None, False

    def get_state(self) -> np.ndarray:
        return np.array([self.t], dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t, self.seed_, self.can_succeed = 0, seed, seed is not None and seed % 2 == 0
        return np.zeros(2, np.float32), {"success": False, "stage": 0}

    def step(self, action):
        self.t += 1
        ENV_STEPS.append((self.seed_, self.t))
        success = self.can_succeed and self.t in range(FIRST_SUCCESS, FIRST_SUCCESS + 5) and float(np.asarray(action)[0]) > 0
        obs = np.array([self.t / self.horizon, float(success)], np.float32)
        return obs, SUCCESS_REWARD if success else STEP_REWARD, False, self.t >= self.horizon, {"success": success, "stage": int(success)}


class Push:
    """Pushes positive; counts its act calls."""

    def __init__(self) -> None:
        self.acts = 0

    def reset(self, env=None, rng=None) -> None:
        pass

    def act(self, obs, env=None):
        self.acts += 1
        return np.ones(1, np.float32)


class BatchedPush(Push):
    """The batched evaluator's policy: counts its act calls per episode row."""

    def start_episodes(self, n: int):
        self.row_acts = np.zeros(n, dtype=int)
        policy = self

        class Episodes(StatelessEpisodes):
            def act(self, obs, rows):
                policy.row_acts[rows] += 1
                return super().act(obs, rows)

        return Episodes(self)


class ScriptedTask(Task):
    name = "scripted_episode_end"
    suite = "toy"
    paper_name = "Scripted"
    stage_names = ("before", "success")
    default_horizon = H
    max_step_reward = MAX_STEP_REWARD

    def make_env(self, horizon: int, **options) -> gym.Env:
        return ScriptedEnv(horizon)

    def make_expert(self) -> Push:
        return Push()


class ScriptedOwnVectorTask(ScriptedTask):
    """Offers its own vector env (as ManiSkill's GPU batch does): one the harness does not build,
    here with SAME_STEP autoreset."""

    name = "scripted_episode_end_vector"

    def make_vector_env(self, horizon: int, num_envs: int, **options):
        return gym.vector.SyncVectorEnv([lambda: ScriptedEnv(horizon)] * num_envs, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


class ScriptedUnboundedTask(ScriptedTask):
    name = "scripted_episode_end_unbounded"
    max_step_reward = None


class ScriptedMethod(Method):
    """Evaluates Push (one by one) and BatchedPush (batched, as a variant) at every eval point;
    trains with positive actions, episode after episode, recording what the env returns, and
    tries one step past the first success-termination (kept in TRAIN_STEPS as "refused")."""

    def train(self, ctx: TrainContext) -> None:
        self.evaluate(ctx)
        env = ctx.make_env()
        tried_past_success = False
        while ctx.online_steps_left > 0:
            env.reset()
            for t in range(1, ctx.online_steps_left + 1):
                _, reward, terminated, truncated, info = env.step(np.ones(1, np.float32))
                TRAIN_STEPS.append({"t": t, "reward": float(reward), "terminated": terminated, "truncated": truncated, "success": info["success"]})
                if terminated or truncated:
                    break
            if TRAIN_STEPS[-1]["terminated"] and not tried_past_success:
                tried_past_success = True
                try:
                    env.step(np.ones(1, np.float32))
                except RuntimeError as exc:
                    TRAIN_STEPS.append({"refused": str(exc)})
            self.evaluate(ctx)

    def evaluate(self, ctx: TrainContext) -> None:
        if ctx.evaluate_if_due(Push()) is not None:
            ctx.evaluate_variant("batched", BatchedPush())


METHOD = "scripted_episode_end_method"
TASKS = (ScriptedTask, ScriptedOwnVectorTask, ScriptedUnboundedTask)
END = EpisodeEnd(end_on_success=True, success_credit="none", horizon=H, max_step_reward=MAX_STEP_REWARD)
END_CREDIT = EpisodeEnd(end_on_success=True, success_credit="remaining", horizon=H, max_step_reward=MAX_STEP_REWARD)
SUCCESS_RETURN = (FIRST_SUCCESS - 1) * STEP_REWARD + SUCCESS_REWARD  # an episode that ends at its first success, no credit
CREDIT = MAX_STEP_REWARD * (H - FIRST_SUCCESS)


@pytest.fixture(autouse=True)
def scripted_registry(monkeypatch):
    registry.discover()
    for task in TASKS:
        monkeypatch.setitem(registry._TASKS, task.name, task)
    monkeypatch.setitem(registry._METHODS, METHOD, ScriptedMethod)
    original = runner.resolve_config
    monkeypatch.setattr(runner, "resolve_config", lambda method, *rest: {} if method == METHOD else original(method, *rest))
    ENV_STEPS.clear()
    TRAIN_STEPS.clear()


def with_smoke(monkeypatch, **changes) -> None:
    """The smoke profile with `changes`, for everything that looks budgets up in this process
    (a budget built in code: budgets.yaml stays the protocol)."""
    profiles = load_budgets() | {"smoke": SMOKE.with_fields(**changes)}
    monkeypatch.setattr(harness.protocol.budget, "load_budgets", lambda text=None: profiles)


def _evaluations(kind: str, end: EpisodeEnd | None) -> tuple[list[dict], dict]:
    """Per-episode metrics and act counts of one evaluator over EVAL_SEEDS (2 sub-envs: 2 waves)."""
    from harness.protocol.vector_evaluation import run_episodes_batched

    task = ScriptedOwnVectorTask() if kind == "own vector" else ScriptedTask()
    end = end or EpisodeEnd()
    if kind == "one by one":
        from harness.protocol.evaluation import run_episode

        env = task.make_env(H)
        episodes, acts = [], []
        for seed in EVAL_SEEDS:
            policy = Push()
            episodes.append(run_episode(env, policy, seed, end))
            acts.append(policy.acts)
        return episodes, {"acts": acts}
    venv = make_eval_vector_env(task, H, 2, 1)
    policy, acts = BatchedPush(), []
    try:
        episodes = []
        for start in (0, 2):
            wave, _ = run_episodes_batched(venv, policy, EVAL_SEEDS[start : start + 2], end)
            episodes += wave
            acts += list(policy.row_acts)
    finally:
        venv.close()
    return episodes, {"acts": acts}


EVALUATORS = ("one by one", "harness vector", "own vector")


@pytest.mark.parametrize("kind", EVALUATORS)
def test_an_evaluation_episode_ends_at_its_first_success_and_success_once_is_unchanged(kind):
    horizon_only, _ = _evaluations(kind, None)
    ENV_STEPS.clear()
    ended, info = _evaluations(kind, END)
    # even seeds succeed at step 5: the episode ends there; odd seeds never succeed and run to the horizon
    assert [e["length"] for e in horizon_only] == [H] * 4
    assert [e["length"] for e in ended] == [FIRST_SUCCESS, H, FIRST_SUCCESS, H]
    assert info["acts"] == [FIRST_SUCCESS, H, FIRST_SUCCESS, H]  # the policy is not asked for a step after the success
    assert [e["success_once"] for e in ended] == [e["success_once"] for e in horizon_only] == [1.0, 0.0, 1.0, 0.0]
    assert [e["success_at_end"] for e in horizon_only] == [0.0] * 4  # the scripted env never succeeds at its last step
    assert [e["success_at_end"] for e in ended] == [e["success_once"] for e in ended]
    assert [e["return"] for e in ended] == [SUCCESS_RETURN, H * STEP_REWARD] * 2
    assert [e["max_stage"] for e in ended] == [1.0, 0.0, 1.0, 0.0]
    if kind == "one by one":  # the env itself is not stepped after the success
        assert [max(t for s, t in ENV_STEPS if s == seed) for seed in EVAL_SEEDS] == [FIRST_SUCCESS, H, FIRST_SUCCESS, H]


@pytest.mark.parametrize("kind", EVALUATORS)
def test_the_success_credit_adds_exactly_max_step_reward_times_the_remaining_steps(kind):
    ended, _ = _evaluations(kind, END)
    credited, _ = _evaluations(kind, END_CREDIT)
    assert [c["return"] - e["return"] for c, e in zip(credited, ended, strict=True)] == [CREDIT, 0.0, CREDIT, 0.0]
    assert [c["length"] for c in credited] == [e["length"] for e in ended]


def test_the_mean_metrics_of_both_evaluators_agree_under_the_setting():
    task = ScriptedTask()
    one = evaluate(task.make_env(H), Push(), EVAL_SEEDS, END_CREDIT)
    venv = make_eval_vector_env(task, H, 2, 1)
    try:
        batched, _ = evaluate_batched(venv, BatchedPush(), EVAL_SEEDS, END_CREDIT)
    finally:
        venv.close()
    assert one == batched
    assert one["success_once"] == one["success_at_end"] == 0.5
    assert one["return"] == pytest.approx((SUCCESS_RETURN + CREDIT + H * STEP_REWARD) / 2)


def _run(tmp_path, task: str = ScriptedTask.name):
    return run_one(RunSpec(METHOD, task, 0, "smoke"), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)


@pytest.mark.parametrize("credit", ["none", "remaining"])
def test_a_run_ends_training_and_evaluation_episodes_at_their_first_success(credit, monkeypatch, tmp_path):
    with_smoke(monkeypatch, end_on_success=True, success_credit=credit)
    outcome = _run(tmp_path)
    assert outcome.state == "done"
    assert outcome.folder.name == "seed0" and outcome.folder.parent.name == "default"  # the same run id as without the setting
    # training: reset seeds 1000000 + j, even j succeed at step 5 (terminated there), odd j run to the horizon
    episodes, episode = [], []
    for step in TRAIN_STEPS:
        if "refused" in step:
            refused = step["refused"]
            continue
        episode.append(step)
        if step["terminated"] or step["truncated"] or sum(len(e) for e in episodes) + len(episode) == SMOKE.online_steps:
            episodes.append(episode)
            episode = []
    assert [len(e) for e in episodes] == [FIRST_SUCCESS, H, FIRST_SUCCESS, SMOKE.online_steps - H - 2 * FIRST_SUCCESS]
    first = episodes[0]
    assert [s["terminated"] for s in first] == [False] * (FIRST_SUCCESS - 1) + [True]
    assert first[-1]["success"] and not first[-1]["truncated"]
    assert first[-1]["reward"] == SUCCESS_REWARD + (CREDIT if credit == "remaining" else 0.0)
    assert [s["reward"] for s in episodes[1]] == [STEP_REWARD] * H  # no success: nothing changes
    assert episodes[1][-1]["truncated"] and not episodes[1][-1]["terminated"]
    assert "reset() the env before the next step" in refused
    # evaluation, one by one (eval.csv) and batched (variants.csv): seeds 100000 (succeeds), 100001 (does not)
    expected_return = (SUCCESS_RETURN + (CREDIT if credit == "remaining" else 0.0) + H * STEP_REWARD) / 2
    for name in ("eval", "variants"):
        rows = pd.read_csv(outcome.folder / f"{name}.csv")
        assert len(rows) == 3  # at env steps 0, 40 (45 actual: the episode that crossed it was not cut) and 80
        assert list(rows["success_once"]) == list(rows["success_at_end"]) == [0.5] * 3
        assert list(rows["length"]) == [(FIRST_SUCCESS + H) / 2] * 3
        assert list(rows["return"]) == pytest.approx([expected_return] * 3)
    assert outcome.summary["final_success_once"] == outcome.summary["final_success_at_end"] == 0.5


def test_without_the_setting_episodes_run_to_the_horizon_and_success_once_is_the_same(tmp_path):
    outcome = _run(tmp_path)
    assert outcome.state == "done"
    assert not any(s.get("terminated") for s in TRAIN_STEPS)
    evals = pd.read_csv(outcome.folder / "eval.csv")
    assert list(evals["success_once"]) == [0.5] * 3  # as with end_on_success
    assert list(evals["success_at_end"]) == [0.0] * 3
    assert list(evals["length"]) == [float(H)] * 3


def test_the_offline_logs_a_run_loads_are_cut_at_their_first_success_and_the_file_is_shared(monkeypatch, tmp_path):
    task = ScriptedTask()
    data_dir = tmp_path / "data"
    full = load_run_dataset(task, SMOKE, data_dir, None)
    path = LogsSpec.from_budget(task, SMOKE).path(data_dir)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    credited = SMOKE.with_fields(end_on_success=True, success_credit="remaining")
    assert LogsSpec.from_budget(task, credited).path(data_dir) == path  # the same cached file for both settings
    cut = load_run_dataset(task, credited, data_dir, None)
    plain_cut = load_run_dataset(task, SMOKE.with_fields(end_on_success=True), data_dir, None)
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before  # the file is left as it was made
    assert (cut.path, cut.sha256) == (full.path, full.sha256)
    assert len(cut.trajectories) == len(full.trajectories) == SMOKE.dataset_episodes
    cuts = 0
    for whole, short, no_credit in zip(full.trajectories, cut.trajectories, plain_cut.trajectories, strict=True):
        assert len(whole) == H  # recorded to the horizon
        if not whole.success_once:
            assert len(short) == H and np.array_equal(short.rewards, whole.rewards)
            continue
        t = int(np.argmax(whole.successes)) + 1  # steps up to and including the first success
        cuts += 1
        assert len(short) == len(no_credit) == t
        assert short.successes[-1] and not short.successes[:-1].any()
        for key in ("observations", "actions", "stages", "successes"):
            assert np.array_equal(getattr(short, key), getattr(whole, key)[:t])
        assert np.array_equal(no_credit.rewards, whole.rewards[:t])
        assert np.array_equal(short.rewards[:-1], whole.rewards[: t - 1])
        assert short.rewards[-1] == whole.rewards[t - 1] + MAX_STEP_REWARD * (H - t)
    assert cuts >= 1  # dataset episodes with an even reset seed: the expert succeeds
    assert any(not t.success_once for t in full.trajectories)  # odd reset seeds never succeed


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"end_on_success": "maybe"}, "budget 'smoke': end_on_success 'maybe' is not a bool (valid: true, false)"),
        ({"end_on_success": True, "success_credit": "all"}, "budget 'smoke': unknown success_credit 'all' (valid: none, remaining)"),
        ({"success_credit": "remaining"}, "budget 'smoke': success_credit 'remaining' needs end_on_success: true"),
    ],
)
def test_bad_values_are_one_line_errors_from_the_yaml_and_from_code(changes, message, monkeypatch, tmp_path, capsys):
    with pytest.raises(UserError) as raised:
        SMOKE.with_fields(**changes)
    assert message in str(raised.value) and "\n" not in str(raised.value)
    text = harness.protocol.budget.resources.files("harness.protocol").joinpath("budgets.yaml").read_text()
    smoke_end = "  horizon: 40\n  end_on_success: false\n  success_credit: none\n"
    assert smoke_end in text
    yaml_values = {"end_on_success": "false", "success_credit": "none"} | {k: ("true" if v is True else str(v)) for k, v in changes.items()}
    changed = text.replace(smoke_end, f"  horizon: 40\n  end_on_success: {yaml_values['end_on_success']}\n  success_credit: {yaml_values['success_credit']}\n")
    original = harness.protocol.budget.load_budgets
    monkeypatch.setattr(harness.protocol.budget, "load_budgets", lambda text=None: original(changed))
    results = tmp_path / "results"
    with pytest.raises(SystemExit) as exited:
        main(["run", "--method", "bc", "--task", ScriptedTask.name, "--budget", "smoke", "--results", str(results), "--data-dir", str(tmp_path / "data"), "--device", "cpu"])
    assert exited.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not results.exists() and not (tmp_path / "data").exists()


def test_the_credit_on_a_task_without_max_step_reward_is_refused_before_any_file(monkeypatch, tmp_path, capsys):
    with_smoke(monkeypatch, end_on_success=True, success_credit="remaining")
    message = f"budget 'smoke': success_credit 'remaining' needs the task's max_step_reward, and task {ScriptedUnboundedTask.name!r} has none (valid for it: success_credit none)"
    with pytest.raises(UserError) as raised:
        _run(tmp_path, ScriptedUnboundedTask.name)
    assert str(raised.value) == message
    with pytest.raises(SystemExit) as exited:
        main(["run", "--method", "bc", "--task", ScriptedUnboundedTask.name, "--budget", "smoke", "--results", str(tmp_path / "results"), "--data-dir", str(tmp_path / "data"), "--device", "cpu"])
    assert exited.value.code == 2
    assert capsys.readouterr().err.strip() == "error: " + message
    assert not (tmp_path / "results").exists() and not (tmp_path / "data").exists()
    # without the credit, the same task runs with end_on_success
    with_smoke(monkeypatch, end_on_success=True)
    assert _run(tmp_path, ScriptedUnboundedTask.name).state == "done"


def test_the_episode_end_benchmark_on_logs_with_known_answers():
    """`harness bench episode_end`'s rows on three hand-made episodes of horizon 10, reward 0.5 a
    step (max_step_reward 1): a success at step 2, one at step 6, and a failure."""
    from benchmarks.episode_end import episode_end_rows, evaluation_steps, inversions
    from harness.dataset import OfflineDataset, Trajectory

    def episode(first_success, quality):
        succ = np.zeros(10, bool)
        if first_success:
            succ[first_success - 1 :] = True
        return Trajectory(np.zeros((10, 2), np.float32), np.zeros((10, 1), np.float32), np.full(10, 0.5, np.float32), np.zeros(10, np.int64), succ, quality=quality)

    dataset = OfflineDataset(trajectories=[episode(2, "expert"), episode(6, "expert"), episode(None, "noisy")], obs_dim=2, act_dim=1)
    rows = {r["setting"]: r for r in episode_end_rows(dataset, horizon=10, max_step_reward=1.0, success_rate=0.5)}
    assert rows["horizon"]["steps_kept"] == 1.0 and rows["horizon"]["g_star"] == 5.0 and rows["horizon"]["inversions"] == 0.0
    cut = rows["on success"]  # returns 1.0, 3.0, 5.0: the failure is the best episode, above both successes
    assert cut["steps_kept"] == pytest.approx(18 / 30) and cut["g_star"] == 5.0 and not cut["g_star_succeeds"] and cut["inversions"] == 1.0
    credited = rows["on success + credit"]  # 1.0 + 8 and 3.0 + 4: both successes back above the failure
    assert credited["g_star"] == 9.0 and credited["g_star_succeeds"] and credited["inversions"] == 0.0
    assert cut["eval_steps"] == pytest.approx((0.5 * 4 + 0.5 * 10) / 10) and rows["horizon"]["eval_steps"] == 1.0
    assert evaluation_steps(np.array([3]), 10, 0.0) == 10.0 and np.isnan(inversions(np.ones(2), np.ones(2, bool)))
    assert [r["setting"] for r in episode_end_rows(dataset, 10, None, 0.5)] == ["horizon", "on success"]  # no bound: no credit row
