"""`her` and `sac` (stable-baselines3 SAC, with and without HerReplayBuffer) under the harness
protocol: in-process crash/resume on the toy task (exact records), and end to end through the
CLI on robosuite's lift with a kill -9 mid-run."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from harness.errors import UserError
from harness.protocol.spec import RunSpec
from harness.records.store import PARTIAL, RunStore
from harness.runner import run_one
from tests.cli_helpers import harness
from tests.crash_helpers import killable_harness, killed_after_evaluation

ONE_THREAD = {"HARNESS_TORCH_THREADS": "1"}


@pytest.fixture(autouse=True)
def _one_torch_thread(monkeypatch):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


@pytest.fixture
def toy_goals(monkeypatch):
    from tests.toy_task import ToyReachTask, toy_goal_view

    monkeypatch.setattr(ToyReachTask, "goal_view", toy_goal_view)


def _run(method, results, data_dir, **kw):
    return run_one(RunSpec(method, "toy_reach", 0, "smoke"), results, data_dir, device="cpu", show_progress=False, **kw)


@pytest.mark.parametrize("method", ["sac", "her"])
def test_crash_mid_online_resumes_to_identical_records(method, toy_goals, tmp_path, monkeypatch):
    data_dir = tmp_path / "data"
    reference = _run(method, tmp_path / "reference", data_dir)
    assert reference.state == "done"
    evals = pd.read_csv(reference.folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80] and list(evals["env_steps_actual"]) == [0, 40, 80]
    train = pd.read_csv(reference.folder / "train.csv")
    assert list(train["phase"]) == ["offline", "offline", "online", "online"]
    # 20 offline gradient steps, then one per online step after learning_starts (10)
    assert list(train["updates"]) == [10, 20, 49, 89]
    assert any((reference.folder / "tensorboard").iterdir())
    config = json.loads((reference.folder / "config.json").read_text())["config"]
    assert config["net_arch"] == [32, 32] and config["batch_size"] == 32

    results = tmp_path / "results"
    with killed_after_evaluation(monkeypatch, 3):  # the final evaluation: the last checkpoint is the episode boundary at step 40
        _run(method, results, data_dir, checkpoint_every_s=0.0)
    folder = RunStore(results).folder(RunSpec(method, "toy_reach", 0, "smoke"))
    assert folder.state() == PARTIAL
    assert folder.load_checkpoint()["harness"]["env_steps"] == 40
    if method == "sac":  # a checkpoint naming SB3's own pickles (.zip / .pkl, as before #30) is refused, not unpickled
        shutil.copytree(results, tmp_path / "old")
        old = RunStore(tmp_path / "old").folder(RunSpec(method, "toy_reach", 0, "smoke"))
        bundle = old.load_checkpoint()
        bundle["method"] |= {"sb3_model": "sb3_model-20-40-1.zip", "sb3_replay": "sb3_replay-20-40-1.pkl"}
        old.save_checkpoint(bundle)
        with pytest.raises(UserError, match="SB3's pickle format"):
            _run(method, tmp_path / "old", data_dir, checkpoint_every_s=0.0)
    resumed = _run(method, results, data_dir, checkpoint_every_s=0.0)
    assert resumed.state == "done" and len(folder.status()["resumed_at"]) == 1
    for name, drop in (("eval", ["wall_s", "eval_wall_s"]), ("train", ["wall_s"])):
        ref = pd.read_csv(reference.folder / f"{name}.csv").drop(columns=drop)
        got = pd.read_csv(resumed.folder / f"{name}.csv").drop(columns=drop)
        pd.testing.assert_frame_equal(ref, got)
    # only the SB3 files of the last checkpoint and its backup are kept
    assert len(list(folder.checkpoint_dir.glob("sb3_model-*.pt"))) == 2


def test_sac_rows_log_the_critics_start_value_beside_the_discounted_return(tmp_path):
    """q_start = min(Q1, Q2)(s0, mu(s0)) of each online episode; discounted_return its sum of
    gamma^t r_t: with gamma = 1 that is the episode's return (the toy's reward is SAC's reward)."""
    spec = RunSpec("sac", "toy_reach", 0, "smoke", (("gamma", 1.0),))
    done = run_one(spec, tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)
    train = pd.read_csv(done.folder / "train.csv")
    online, offline = train[train.phase == "online"], train[train.phase == "offline"]
    assert offline[["q_start", "discounted_return"]].isna().all().all()
    assert np.isfinite(online["q_start"]).all() and online["q_start"].nunique() == len(online)  # one value per episode, the critics move
    np.testing.assert_allclose(online["discounted_return"], online["episode_return"], rtol=1e-6)
    assert (online["episode_return"] < 0).all()  # minus distances: a sum of negative rewards


def test_her_replay_holds_the_logs_as_goal_episodes_with_consistent_relabelling(toy_goals, tmp_path):
    """The logged episodes enter HerReplayBuffer with their boundaries; relabelled samples get the
    goal view's reward, and a goal relabelled with its own achieved goal is a success."""
    from stable_baselines3 import SAC, HerReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv

    from harness.logs.cache import LogsSpec, load_or_make_logs
    from harness.protocol.budget import get_budget
    from harness.registry import get_task
    from methods.her.sb3_run import load_offline_logs

    task = get_task("toy_reach")
    budget = get_budget("smoke")
    dataset = load_or_make_logs(task, LogsSpec.from_budget(task, budget), tmp_path / "data")
    env = task.goal_view(task.make_env(40))

    class Ctx:
        pass

    ctx = Ctx()
    ctx.dataset = dataset
    model = SAC("MultiInputPolicy", DummyVecEnv([lambda: env]), buffer_size=1000, replay_buffer_class=HerReplayBuffer, policy_kwargs={"net_arch": [8]})
    added = load_offline_logs(model, ctx, env)
    buffer = model.replay_buffer
    assert added == dataset.transitions - len(dataset.trajectories) == buffer.pos
    lengths = buffer.ep_length[: buffer.pos, 0]
    assert set(lengths) == {len(t) - 1 for t in dataset.trajectories}
    assert buffer.dones[: buffer.pos, 0].sum() == len(dataset.trajectories) == buffer.timeouts[: buffer.pos, 0].sum()
    np.random.seed(0)
    sample = buffer.sample(256)
    obs = {k: v.numpy() for k, v in sample.next_observations.items()}
    expected = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], None)
    np.testing.assert_array_equal(sample.rewards.numpy()[:, 0], expected)
    assert set(np.unique(expected)) <= {-1.0, 0.0}
    achieved = buffer.next_observations["achieved_goal"][: buffer.pos, 0]
    assert np.all(env.compute_reward(achieved, achieved, None) == 0.0)


# -- end to end through the CLI on robosuite's lift ------------------------------------------------


def _lift_args(method, results, data):
    return ("run", "--method", method, "--task", "lift", "--budget", "smoke", "--results", str(results), "--data-dir", str(data))


@pytest.fixture(scope="module")
def lift_data(tmp_path_factory):
    from harness.logs.cache import LogsSpec, load_or_make_logs
    from harness.protocol.budget import get_budget
    from harness.registry import get_task

    data = tmp_path_factory.mktemp("her_lift_data")
    task = get_task("lift")
    load_or_make_logs(task, LogsSpec.from_budget(task, get_budget("smoke")), data)
    return data


@pytest.mark.parametrize("method", ["her", "sac"])
def test_cli_run_kill_9_and_resume_on_lift(method, lift_data, tmp_path):
    results = tmp_path / "results"
    folder = results / "smoke" / "lift" / method / "default" / "seed0"
    # killed right after online training checkpointed at an episode boundary (env step 40)
    killed = killable_harness(*_lift_args(method, results, lift_data), kill="checkpoint:40", env={"HARNESS_CHECKPOINT_EVERY_S": "0"} | ONE_THREAD)
    assert killed.returncode == -9, killed.stderr[-2000:]
    assert RunStore(results).folder(RunSpec(method, "lift", 0, "smoke")).load_checkpoint()["harness"]["env_steps"] == 40
    assert any(folder.glob("checkpoints/sb3_model-*-40-*.pt"))
    assert not (folder / "summary.json").exists()
    resumed = harness(*_lift_args(method, results, lift_data), env=ONE_THREAD)
    assert resumed.returncode == 0, resumed.stderr + resumed.stdout
    status = json.loads((folder / "status.json").read_text())
    assert status["state"] == "done" and len(status["resumed_at"]) == 1 and "harness run" in status["command"]
    evals = pd.read_csv(folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80] and evals["length"].eq(40).all()
    assert list(evals["phase"]) == ["offline", "online", "online"]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["final_success_once"] == evals["success_once"].iloc[-1] and summary["env_steps"] == 80
    train = pd.read_csv(folder / "train.csv")
    assert list(train["phase"]) == ["offline", "offline", "online", "online"]
    if method == "sac":  # a finished run is skipped (one method is enough: the store is shared)
        again = harness(*_lift_args(method, results, lift_data), env=ONE_THREAD)
        assert again.returncode == 0 and "skipped" in again.stdout


def test_bad_settings_fail_before_any_file_is_written(tmp_path):
    from harness.errors import UserError

    for method, key, value, message in (("her", "goal_selection_strategy", "best", "valid: future, final, episode"), ("sac", "net_arch", [], "net_arch"), ("her", "ent_coef", "sometimes", "ent_coef")):
        with pytest.raises(UserError, match=message):
            run_one(RunSpec(method, "toy_reach", 0, "smoke", ((key, value),)), tmp_path / "r", tmp_path / "d", device="cpu", show_progress=False)
    assert not (tmp_path / "r").exists()
