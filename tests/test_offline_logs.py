import hashlib
import json

import h5py
import numpy as np
import pytest

from harness.errors import UserError
from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.logs.robomimic_hdf5 import checksum_path, read_dataset
from harness.protocol.budget import get_budget
from harness.protocol.quality_levels import Corruptor, allocate_levels
from harness.registry import get_task


@pytest.fixture
def logs(data_dir):
    task = get_task("toy_reach")
    spec = LogsSpec.from_budget(task, get_budget("quick"), episodes=10)
    dataset = load_or_make_logs(task, spec, data_dir)
    return task, spec, dataset, spec.path(data_dir)


def test_round_trip_and_make_up(logs):
    task, spec, dataset, path = logs
    assert len(dataset.trajectories) == 10
    assert dataset.obs_dim == 4 and dataset.act_dim == 2
    assert checksum_path(path).exists()
    again = read_dataset(path)
    for a, b in zip(dataset.trajectories, again.trajectories, strict=True):
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
        assert a.quality == b.quality
    make_up = {row["quality"]: row for row in dataset.make_up()}
    assert sum(r["episodes"] for r in make_up.values()) == 10
    assert make_up["expert"]["success_rate"] == 1.0  # the toy expert always reaches the goal
    with h5py.File(path) as f:  # robomimic layout
        demo = f["data/demo_0"]
        assert {"obs", "next_obs", "actions", "rewards", "dones", "states"} <= set(demo)
        assert set(demo["obs"]) == {"object", "robot0_eef_pos"}
        assert "env_args" in f["data"].attrs
        assert set(f["mask"]) == set(make_up)


def test_generation_is_deterministic(logs, tmp_path):
    task, spec, dataset, _ = logs
    other = load_or_make_logs(task, spec, tmp_path / "other")
    assert other.sha256 == dataset.sha256


def test_checksum_mismatch_is_a_user_error(logs):
    _, _, _, path = logs
    with h5py.File(path, "r+") as f:
        f["data/demo_0/actions"][0, 0] = 0.123
    with pytest.raises(UserError, match="corrupt"):
        read_dataset(path)


def test_truncated_file_is_a_user_error(logs):
    _, _, _, path = logs
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    checksum_path(path).unlink()
    with pytest.raises(UserError, match="unreadable"):
        read_dataset(path)


def test_level_allocation_exact_counts():
    levels = allocate_levels({"expert": 0.3, "noisy": 0.3, "random": 0.4}, 10, np.random.default_rng(0))
    assert sorted(levels).count("expert") == 3 and levels.count("random") == 4


def test_corruptors_stay_in_range_and_differ():
    rng = np.random.default_rng(0)
    a = np.full(7, 0.9, dtype=np.float32)
    for level in ("expert", "noisy", "perturbed", "early_stop", "random"):
        c = Corruptor(level, rng, horizon=100)
        out = np.array([c.act(a, t) for t in range(100)])
        assert out.min() >= -1 and out.max() <= 1
        if level == "expert":
            assert np.all(out == a)
        else:
            assert not np.all(out == a)


def test_noisy_level_sigma_follows_the_task_noise_scale():
    a = np.zeros(7, dtype=np.float32)
    for sigma in (0.3, 0.15):
        c = Corruptor("noisy", np.random.default_rng(0), horizon=100, noise_sigma=sigma)
        out = np.array([c.act(a, t) for t in range(2000)])
        assert out.std() == pytest.approx(sigma, rel=0.05)


def test_noise_scale_is_part_of_the_logs_identity():
    budget = get_budget("quick")
    robosuite = LogsSpec.from_budget(get_task("lift"), budget)
    maniskill = LogsSpec.from_budget(get_task("pick_cube"), budget)
    assert robosuite.noise_scale == 1.0 and maniskill.noise_scale == 0.5
    unscaled = LogsSpec(**{**maniskill.__dict__, "noise_scale": 1.0})
    assert maniskill.file_name() != unscaled.file_name()
    # scale 1 keeps the file name of an unscaled task (robosuite's logs_version aside)
    unversioned = LogsSpec(**{**robosuite.__dict__, "logs_version": 0})
    assert unscaled.file_name() == unversioned.file_name().replace("lift-", "pick_cube-").replace("-h100-", "-h50-")


def test_logs_made_with_the_old_early_stop_level_are_not_reused():
    budget = get_budget("quick")
    spec = LogsSpec.from_budget(get_task("lift"), budget)
    # the name quick's lift logs had while early_stop stopped at a fraction of the horizon
    assert not spec.file_name().endswith("mix8a574c15.hdf5")
    # a mix without early_stop keeps its name (smoke caches of a task at logs_version 0 stay valid)
    smoke = LogsSpec.from_budget(get_task("pick_cube"), get_budget("smoke"))
    smoke = LogsSpec(**{**smoke.__dict__, "noise_scale": 1.0})
    legacy_key = json.dumps(smoke.mix)
    assert smoke.file_name().endswith(f"mix{hashlib.sha256(legacy_key.encode()).hexdigest()[:8]}.hdf5")


def test_early_stop_stops_on_reaching_its_critical_stage_and_holds_the_gripper():
    for seed in range(20):
        c = Corruptor("early_stop", np.random.default_rng(seed), horizon=100, n_stages=5)
        assert 1 <= c.stop_stage <= 3  # strictly between the first and the last stage
        a = np.array([0.5, -0.5, 0.2, 0.0, 0.0, 0.0, -1.0], dtype=np.float32)
        stages = [0] * 10 + [c.stop_stage] * 5 + [0] * 5  # the label may fall back: the stop stays
        out = []
        for t, s in enumerate(stages):
            assert not c.finished
            out.append(c.act(a, t, s))
        out = np.array(out)
        assert np.all(out[:10] == a)
        assert np.all(out[10:, :-1] == 0.0) and np.all(out[10:, -1] == -1.0)
        assert c.finished  # 10 steps held (EARLY_STOP_DWELL): the logged episode ends
    # without stage labels (fewer than 3 stages): the horizon-fraction stop
    c = Corruptor("early_stop", np.random.default_rng(0), horizon=100, n_stages=2)
    assert c.stop_stage == -1 and 30 <= c.stop_at <= 80


def test_wide_obs_keys_are_compressed(tmp_path):
    from harness.logs.robomimic_hdf5 import COMPRESS_KEYS_FROM, write_dataset

    width = COMPRESS_KEYS_FROM
    episode = {
        "obs": np.zeros((3, width + 2), np.float32),
        "next_obs": np.zeros((3, width + 2), np.float32),
        "actions": np.zeros((3, 2), np.float32),
        "rewards": np.zeros(3, np.float32),
        "states": np.zeros((3, 4)),
        "stages": np.zeros(3, np.int64),
        "successes": np.zeros(3, bool),
        "quality": "expert",
        "reset_seed": 0,
    }
    path = tmp_path / "wide.hdf5"
    write_dataset(path, [episode], [("proprio", 2), ("image", width)], {"task": "t"})
    with h5py.File(path, "r") as f:
        assert f["data/demo_0/obs/image"].compression == "lzf" and f["data/demo_0/obs/proprio"].compression is None
    assert read_dataset(path).trajectories[0].observations.shape == (3, width + 2)
