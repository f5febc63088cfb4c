"""Our robosuite logs work in robomimic's tools: a fresh `robosuite.make(env_name, **env_kwargs)`
from the file's `env_args`, restored the way robomimic's `reset_to` restores a demo (its model
XML `model_file`, then `states[0]`), replays every recorded step within 1e-3 and agrees with
the stored per-step success; robomimic's own `SequenceDataset` reads the file.

Outside CI the module is skipped when robosuite is missing, and the SequenceDataset test when
robomimic is (`pip install --no-deps robomimic==0.3.0`, see README); with CI=true both fail instead.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np
import pytest

from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.logs.robomimic_hdf5 import read_dataset
from harness.protocol.budget import get_budget
from harness.registry import get_task

IN_CI = os.environ.get("CI") == "true"
if not IN_CI:
    pytest.importorskip("robosuite")

TASKS = ("lift", "block_stack", "nut_assembly", "door_open", "pick_place")
MAX_DEVIATION = 1e-3
# two demos a task (the expert, and the noisy level whose jitter drifted most before the fix), 30 steps
SPEC = {"episodes": 2, "mix": (("expert", 0.5), ("noisy", 0.5)), "seed": 0, "horizon": 30}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    data_dir = tmp_path_factory.mktemp("data")
    return {name: Path(load_or_make_logs(get_task(name), LogsSpec(task=name, logs_version=get_task(name).logs_version, **SPEC), data_dir).path) for name in TASKS}


@pytest.mark.parametrize("name", TASKS)
def test_every_demo_replays_from_its_model_file_and_first_state(logs, name):
    from tasks.robosuite.replay import make_env_from_args, replay_demo

    with h5py.File(logs[name], "r") as f:
        env = make_env_from_args(json.loads(f["data"].attrs["env_args"]))
        try:
            for demo in f["data"].values():
                assert "model_file" in demo.attrs and demo.attrs["model_file"].startswith("<mujoco")
                assert isinstance(json.loads(demo.attrs["ep_meta"]), dict)
                result = replay_demo(env, demo.attrs["model_file"], demo["states"][()], demo["actions"][()], demo.attrs["ep_meta"])
                assert result.max_deviation <= MAX_DEVIATION, f"{name} {demo.name}: {result.max_deviation:.3g}"
                np.testing.assert_array_equal(result.successes, demo["successes"][()])
        finally:
            env.close()


def test_cached_logs_from_before_replayable_starts_get_a_new_name():
    spec = LogsSpec.from_budget(get_task("lift"), get_budget("smoke"))
    assert spec.logs_version == 1
    assert spec.file_name() != LogsSpec(**{**spec.__dict__, "logs_version": 0}).file_name()


def test_a_file_without_model_file_still_loads_for_training(logs, tmp_path):
    plain = tmp_path / "users_robomimic.hdf5"
    plain.write_bytes(logs["lift"].read_bytes())
    with h5py.File(plain, "r+") as f:
        for demo in f["data"].values():
            del demo.attrs["model_file"], demo.attrs["ep_meta"]
    ours, theirs = read_dataset(logs["lift"]), read_dataset(plain)
    np.testing.assert_array_equal(theirs.trajectories[0].actions, ours.trajectories[0].actions)


def test_robomimic_sequence_dataset_reads_our_file(logs):
    if not IN_CI:
        pytest.importorskip("robomimic")
    import robomimic.utils.obs_utils as obs_utils
    from robomimic.utils.dataset import SequenceDataset

    obs_keys = ["object", "robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos"]
    obs_utils.initialize_obs_utils_with_obs_specs({"obs": {"low_dim": obs_keys}})
    ours = read_dataset(logs["lift"])
    dataset = SequenceDataset(hdf5_path=str(logs["lift"]), obs_keys=obs_keys, dataset_keys=["actions", "rewards", "dones"], seq_length=10, hdf5_use_swmr=False)
    assert len(dataset) == ours.transitions and dataset.n_demos == len(ours.trajectories)
    first = dataset[0]
    np.testing.assert_allclose(first["actions"], ours.trajectories[0].actions[:10])
    np.testing.assert_allclose(np.concatenate([first["obs"][k][0] for k in obs_keys]), ours.trajectories[0].observations[0])
    quality = SequenceDataset(hdf5_path=str(logs["lift"]), obs_keys=obs_keys, dataset_keys=["actions"], filter_by_attribute="expert", hdf5_use_swmr=False)
    assert quality.n_demos == 1
