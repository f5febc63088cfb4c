"""The DT's online phase: rollout exploration of its own (never the evaluation's), return targets
capped at what the task can attain, the online learning rate taking over at the phase boundary,
the evaluation's weight average, and the online share of each batch."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from harness.errors import UserError
from harness.protocol.spec import RunSpec
from harness.runner import run_one
from methods.dt.exploration import RolloutExploration
from methods.dt.learner import DTLearner
from methods.dt.model import DTShape
from methods.dt.policy import DTPolicy, target_return
from methods.dt.replay import ReplayBuffer
from methods.dt.sampling.sampler_api import SampledBatch
from methods.dt.training import online_learning_rate
from methods.dt.weight_average import WeightAverage
from methods.obs_normalizer import ObsNormalizer
from tests.test_dt_learner import CFG

OBS, ACT, H = 4, 3, 5
NOISE = {"rollout_noise": "added", "rollout_noise_std": 0.0, "rollout_noise_std_per_dim": None, "rollout_noise_correlation": 0.0, "rollout_noise_episodes": 1.0}


@pytest.fixture(autouse=True)
def _one_torch_thread(one_torch_thread):
    yield


def _learner(seed=0):
    torch.manual_seed(seed)
    shape = DTShape(obs_dim=OBS, act_dim=ACT, context=H, max_timestep=50, embed_dim=16, n_layers=1, n_heads=2, dropout=0.1)
    return DTLearner(shape, CFG, ObsNormalizer(np.zeros(OBS, np.float32), np.ones(OBS, np.float32)), "cpu")


def _episode(policy, steps=20):
    policy.reset()
    return np.stack([policy.act(np.full(OBS, 0.1 * t, np.float32)) for t in range(steps)])


def _exploration(seed=0, **cfg):
    return RolloutExploration(NOISE | cfg, ACT, np.random.default_rng(seed))


def test_rollout_noise_reaches_only_the_rollout_policy_and_only_its_noisy_dimensions():
    learner = _learner()
    mean = _episode(DTPolicy(learner, 3.0, 30))
    np.testing.assert_array_equal(_episode(DTPolicy(learner, 3.0, 30, exploration=_exploration())), mean)  # σ = 0: the mean action
    noisy = _episode(DTPolicy(learner, 3.0, 30, exploration=_exploration(rollout_noise_std_per_dim=[0.3, 0.0, 0.3])))
    assert np.abs(noisy[:, [0, 2]] - mean[:, [0, 2]]).max() > 0.05
    # the same weights evaluated again after the noisy rollout: still exactly the mean action
    np.testing.assert_array_equal(_episode(DTPolicy(learner, 3.0, 30)), mean)
    never = _episode(DTPolicy(learner, 3.0, 30, exploration=_exploration(rollout_noise_std=0.5, rollout_noise_episodes=0.0)))
    np.testing.assert_array_equal(never, mean)
    with pytest.raises(ValueError, match="one episode at a time"):
        DTPolicy(learner, 3.0, 30, exploration=_exploration()).start_episodes(2)


def test_noise_per_dimension_only_on_the_dimensions_given():
    """One step from the same context: dimension 1 has σ = 0 and gets the mean exactly."""
    learner = _learner()
    mean = DTPolicy(learner, 3.0, 30)
    mean.reset()
    first = mean.act(np.zeros(OBS, np.float32))
    for seed in range(5):
        policy = DTPolicy(learner, 3.0, 30, exploration=_exploration(seed, rollout_noise_std_per_dim=[0.3, 0.0, 0.3]))
        policy.reset()
        a = policy.act(np.zeros(OBS, np.float32))
        assert a[1] == first[1] and a[0] != first[0]


def test_noise_correlation_and_episode_share_are_what_they_say():
    e = _exploration(1, rollout_noise_std=1.0, rollout_noise_correlation=0.8)
    e.start_episode()
    zero = torch.zeros(ACT, dtype=torch.float64)
    eps = np.stack([e.act(zero, zero).numpy() for _ in range(20000)])
    assert np.corrcoef(eps[1:, 0], eps[:-1, 0])[0, 1] == pytest.approx(0.8, abs=0.02)
    assert eps.std() == pytest.approx(1.0, abs=0.05)  # the AR(1) keeps the marginal σ
    share = _exploration(2, rollout_noise_std=0.1, rollout_noise_episodes=0.3)
    noisy = []
    for _ in range(4000):
        share.start_episode()
        noisy.append(share.noisy)
    assert np.mean(noisy) == pytest.approx(0.3, abs=0.03)


def test_bad_exploration_settings_are_refused_in_one_line():
    with pytest.raises(UserError, match="rollout_noise_std_per_dim.*2 values.*3 action dimensions"):
        _exploration(rollout_noise_std_per_dim=[0.1, 0.1])
    from methods.dt.exploration import check_exploration_config

    for bad in ({"rollout_noise": "ou"}, {"rollout_noise_std": -0.1}, {"rollout_noise_std_per_dim": [0.1, -1]}, {"rollout_noise_correlation": 1.0}, {"rollout_noise_episodes": 1.5}):
        with pytest.raises(UserError, match=f"{next(iter(bad))}=.*valid"):
            check_exploration_config(NOISE | bad)


def test_targets_are_capped_at_the_tasks_max_return():
    assert target_return(200.0, 1.5, max_return=250.0) == 250.0
    assert target_return(200.0, 1.0, max_return=250.0) == 200.0
    assert target_return(-4.0, 3.0, max_return=0.0) == 0.0
    assert target_return(200.0, 1.5) == 300.0  # no bound known: no cap


def test_online_learning_rate_schedules():
    cfg = {"lr": 1e-3, "online_lr": None, "online_lr_decay": "none"}
    assert online_learning_rate(cfg, 5, 10) is None  # the pretraining schedule goes on
    assert online_learning_rate(cfg | {"online_lr": 1e-4}, 7, 10) == 1e-4
    assert online_learning_rate(cfg | {"online_lr_decay": "linear"}, 5, 10) == pytest.approx(5e-4)
    cosine = cfg | {"online_lr": 1e-4, "online_lr_decay": "cosine"}
    assert [online_learning_rate(cosine, d, 10) for d in (0, 5, 10, 20)] == pytest.approx([1e-4, 5e-5, 0.0, 0.0])


def test_weight_average_tracks_the_weights_and_restores():
    learner = _learner()
    ema = WeightAverage(learner.model, 0.5)
    before = [p.detach().clone() for p in ema.model.parameters()]
    buffer = ReplayBuffer(10, H)
    buffer.add(_small_traj())
    x = learner.inputs(buffer.windows(np.arange(8)))
    learner.update(x, np.ones(8))
    ema.update(learner.model)
    for old, avg, new in zip(before, ema.model.parameters(), learner.model.parameters(), strict=True):
        torch.testing.assert_close(avg, 0.5 * old + 0.5 * new.detach())
    twin = WeightAverage(_learner(1).model, 0.5)
    twin.load_state_dict(ema.state_dict())
    for a, b in zip(twin.model.parameters(), ema.model.parameters(), strict=True):
        torch.testing.assert_close(a, b)
    assert not any(p.requires_grad for p in ema.model.parameters())


def _small_traj(T=12, seed=0, online=False):
    from harness.dataset import Trajectory

    rng = np.random.default_rng(seed)
    return Trajectory(rng.normal(size=(T, OBS)).astype(np.float32), np.tanh(rng.normal(size=(T, ACT))).astype(np.float32), rng.normal(size=T).astype(np.float32), rng.integers(0, 3, T), np.zeros(T, bool), quality="online" if online else "expert")


def test_buffer_knows_its_online_windows():
    buffer = ReplayBuffer(3, H)
    buffer.add(_small_traj(10, 0), offline_index=0)
    buffer.add(_small_traj(6, 1), offline_index=1)
    assert len(buffer.online_window_ids) == 0
    buffer.add(_small_traj(4, 2))  # an online rollout
    np.testing.assert_array_equal(buffer.online_window_ids, np.arange(16, 20))
    buffer.add(_small_traj(5, 3))  # evicts the first offline episode
    np.testing.assert_array_equal(buffer.online_window_ids, np.arange(6, 15))
    np.testing.assert_array_equal(buffer.is_online(np.array([0, 5, 6, 14])), [False, False, True, True])


# --- whole runs on the toy task (smoke budget: 80 online env steps, episodes of 40)


def _run(tmp_path, data_dir, method="dt", **overrides):
    spec = RunSpec(method, "toy_reach", 0, "smoke", tuple(sorted(overrides.items())))
    run = run_one(spec, tmp_path / "results", data_dir, device="cpu", show_progress=False)
    assert run.state == "done"
    return {name: pd.read_csv(run.folder / f"{name}.csv") for name in ("eval", "train")}


def test_rollout_noise_changes_the_rollouts_and_nothing_before_them(tmp_path, data_dir):
    plain = _run(tmp_path / "a", data_dir)
    noisy = _run(tmp_path / "b", data_dir, rollout_noise_std=0.5, rollout_noise_correlation=0.5)
    keep = ["success_once", "return", "length", "max_stage"]
    pd.testing.assert_frame_equal(plain["eval"].loc[[0], keep], noisy["eval"].loc[[0], keep])  # step 0: the same pretrained policy
    offline = [c for c in plain["train"].columns if c not in ("wall_s",)]
    pd.testing.assert_frame_equal(plain["train"].query("phase == 'offline'")[offline], noisy["train"].query("phase == 'offline'")[offline])
    online_plain, online_noisy = plain["train"].query("phase == 'online'"), noisy["train"].query("phase == 'online'")
    assert (online_plain["rollout_noisy"] == 0).all() and (online_noisy["rollout_noisy"] == 1).all()
    assert not np.allclose(online_plain["episode_return"], online_noisy["episode_return"])


def test_rollout_target_is_logged_and_capped(tmp_path, data_dir):
    """The toy task's reward is minus a distance (max_step_reward 0): 3 × G* < 0 would be -G* > 0."""
    train = _run(tmp_path, data_dir, rollout_target_mult=3.0)["train"]
    g_star = train["g_star"].iloc[0]
    assert g_star < 0 and (train["rollout_target"] == 0.0).all() and (train["eval_target"] == g_star).all()


def test_online_learning_rate_takes_over_at_the_phase_boundary(tmp_path, data_dir):
    train = _run(tmp_path, data_dir, online_lr=2.5e-4, online_lr_decay="linear")["train"]
    offline, online = train.query("phase == 'offline'"), train.query("phase == 'online'")
    assert offline["lr"].iloc[-1] == pytest.approx(1e-3)  # smoke: the pretraining lr after its warm-up
    # one row per online episode, its lr the one of the episode's last update: 2.5e-4·(1 - done/planned)
    planned = 80
    done = online["online_updates"].to_numpy() - 1
    np.testing.assert_allclose(online["lr"], 2.5e-4 * (1 - done / planned), rtol=1e-6)


def test_online_batch_share_is_exact(tmp_path, data_dir):
    """The share of the online batches' windows drawn from online episodes: at least the set share
    (uniform replay adds its own online draws), and with uniform replay alone about the buffer's share."""
    train = _run(tmp_path / "a", data_dir, online_batch_share=0.5)["train"].query("phase == 'online'")
    assert (train["online_batch_share"] >= 0.5).all()
    plain = _run(tmp_path / "b", data_dir)["train"].query("phase == 'online'")
    assert (plain["online_batch_share"] < 0.5).all()


def test_with_online_share_composes_the_batch_exactly():
    from methods.dt.training import DTTraining

    run = DTTraining.__new__(DTTraining)
    run.batch_size = 8
    batch = SampledBatch(np.array([0, 1, 2, 3, 4]), np.array([0.1, 0.1, 0.2, 0.2, 0.4]))
    full = run.with_online_share(batch, np.array([20, 21, 22]))
    np.testing.assert_array_equal(full.ids, [0, 1, 2, 3, 4, 20, 21, 22])
    np.testing.assert_allclose(full.weights, np.r_[np.array([0.1, 0.1, 0.2, 0.2, 0.4]) * 5 / 8, [1 / 8] * 3])
    assert math.isclose(full.weights.sum(), 1.0)


def test_ema_evaluates_other_weights_than_the_learner(tmp_path, data_dir):
    plain = _run(tmp_path / "a", data_dir)["eval"]
    ema = _run(tmp_path / "b", data_dir, ema_decay=0.9)["eval"]
    assert not np.allclose(plain["return"], ema["return"])


ONLINE_SETTINGS = ("ema_decay=0.9", "online_batch_share=0.5", "rollout_noise_std=0.3", "rollout_noise_correlation=0.5", "rollout_noise_episodes=0.5", "online_lr=2e-4", "online_lr_decay=cosine")


def test_kill_9_with_every_online_setting_resumes_to_identical_records(tmp_path):
    """A real `kill -9` through the CLI after the evaluation at env step 40 (before its checkpoint):
    the resumed run's records equal an uninterrupted run's, so the weight average, the exploration
    stream and the online-share stream are checkpointed and restored exactly."""
    from tests.crash_helpers import killable_harness

    env = {"HARNESS_TORCH_THREADS": "1", "HARNESS_CHECKPOINT_EVERY_S": "0"}
    sets = [arg for s in ONLINE_SETTINGS for arg in ("--set", s)]

    def harness(results, kill=""):
        args = ("run", "--method", "dt", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--workers", "1", "--results", str(results), "--data-dir", str(tmp_path / "data"), *sets)
        return killable_harness(*args, kill=kill, env=env)

    assert harness(tmp_path / "reference").returncode == 0
    assert harness(tmp_path / "killed", kill="evaluation:2").returncode == -9
    assert harness(tmp_path / "killed").returncode == 0
    (expected,), (got,) = (list((tmp_path / r).glob("smoke/toy_reach/dt/set-*/seed0")) for r in ("reference", "killed"))
    for name in ("eval", "train"):
        frames = [pd.read_csv(f / f"{name}.csv").drop(columns=["wall_s", "eval_wall_s"], errors="ignore") for f in (expected, got)]
        pd.testing.assert_frame_equal(*frames)
    assert len(pd.read_json(got / "status.json", typ="series")["resumed_at"]) == 1


def test_a_checkpoint_from_before_the_online_settings_resumes(tmp_path):
    """A checkpoint written before the EMA, the exploration stream and the online share existed
    (their keys stripped from a real one) resumes: those start afresh, the run finishes."""
    from tests.crash_helpers import killable_harness

    env = {"HARNESS_TORCH_THREADS": "1", "HARNESS_CHECKPOINT_EVERY_S": "0"}
    args = ("run", "--method", "dt", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--workers", "1", "--results", str(tmp_path / "r"), "--data-dir", str(tmp_path / "data"), "--set", "ema_decay=0.9")
    assert killable_harness(*args, kill="evaluation:2", env=env).returncode == -9
    (folder,) = (tmp_path / "r").glob("smoke/toy_reach/dt/set-*/seed0")
    for path in (folder / "checkpoints").iterdir():
        bundle = torch.load(path, map_location="cpu", weights_only=False)
        for key in ("ema", "exploration", "online_share_rng"):
            bundle["method"].pop(key)
        torch.save(bundle, path)
    assert killable_harness(*args, env=env).returncode == 0
    assert len(pd.read_csv(folder / "eval.csv")) == 3
