"""The simulated Target Grasp twin (tasks/twin/env.py): the task contract, the IK tracking of
end-effector deltas, and the scripted expert's success."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")

from harness.registry import get_task  # noqa: E402


@pytest.fixture(scope="module")
def twin():
    task = get_task("target_grasp")
    env = task.make_env(60)
    yield task, env
    env.close()


def test_contract_seeded_resets_and_observation_layout(twin):
    task, env = twin
    assert task.suite == "sim_twin" and env.action_space.shape == (7,) and env.observation_space.dtype == np.float32
    obs_a, info = env.reset(seed=3)
    state_a = env.get_state()
    assert obs_a.shape == env.observation_space.shape == (sum(env.obs_key_sizes),) and info == {"success": False, "stage": 0}
    actions = np.random.default_rng(0).uniform(-1, 1, size=(5, 7))
    after_a = [env.step(a)[0] for a in actions]
    obs_b, _ = env.reset(seed=3)
    after_b = [env.step(a)[0] for a in actions]
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(np.array(after_a), np.array(after_b))
    assert np.array_equal(state_a[1:], env.get_state()[1:]) is False  # the state moved with the actions
    one_hot = obs_a[-3:]
    assert sorted(one_hot.tolist()) == [0.0, 0.0, 1.0] and int(np.argmax(one_hot)) == env.target_index
    targets = {env.reset(seed=s)[0][-3:].argmax() for s in range(8)}
    assert len(targets) > 1


def test_end_effector_deltas_are_tracked_by_the_ik(twin):
    _, env = twin
    env.reset(seed=0)
    start = env.grip_pos()
    for _ in range(4):
        env.step(np.array([0, 0, -1.0, 0, 0, 0, -1]))  # down 10 mm a step
    assert abs(start[2] - env.grip_pos()[2] - 0.04) < 0.004 and np.linalg.norm(env.grip_pos()[:2] - start[:2]) < 0.003
    yaw = env.grip_yaw()
    for _ in range(4):
        env.step(np.array([0, 0, 0, 0, 0, 1.0, -1]))  # turn 5 deg a step about the vertical
    assert abs(np.degrees(env.grip_yaw() - yaw) - 20.0) < 2.0
    for _ in range(30):
        env.step(np.array([1.0, 0, 1.0, 0, 0, 0, -1]))  # pushes into the workspace box's corner
    assert env.target_pos[0] <= 0.24 + 1e-9 and env.target_pos[2] <= 0.13 + 1e-9


def test_the_expert_succeeds_and_stages_rise(twin):
    task, env = twin
    expert = task.make_expert()
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        expert.reset(env, np.random.default_rng(seed))
        infos = []
        for _ in range(60):
            obs, reward, _, truncated, info = env.step(expert.act(obs, env))
            infos.append(info)
        stages = [i["stage"] for i in infos]
        assert stages[0] == 0 and 1 in stages and infos[-1]["success"] and infos[-1]["stage"] == 2
        first = next(t for t, i in enumerate(infos) if i["success"])
        assert all(i["stage"] == 2 for i in infos[first - 9 : first + 1])  # the 10-step dwell


def test_high_shelf_expert_places_the_cube_on_the_observed_spot():
    task = get_task("high_shelf")
    env = task.make_env(60)
    expert = task.make_expert()
    obs, info = env.reset(seed=4)
    assert task.suite == "sim_twin" and info["stage"] == 0
    np.testing.assert_allclose(obs[-5:-2], env.spot, atol=1e-6)  # the spot is observed
    expert.reset(env, np.random.default_rng(4))
    infos = []
    for _ in range(60):
        obs, _, _, _, info = env.step(expert.act(obs, env))
        infos.append(info)
    stages = [i["stage"] for i in infos]
    first = next(t for t, i in enumerate(infos) if i["success"])
    assert {1, 2} <= set(stages[:first]) and infos[-1]["success"] and stages[-1] == 3
    assert np.linalg.norm(env.item_pos(0)[:2] - env.spot[:2]) <= 0.015 and not env.grasped(0)
    env.close()


def test_stacking_expert_stacks_green_then_red_on_blue():
    task = get_task("stacking")
    env = task.make_env(100)
    expert = task.make_expert()
    obs, _ = env.reset(seed=1)
    expert.reset(env, np.random.default_rng(1))
    stages = []
    for _ in range(100):
        obs, _, _, _, info = env.step(expert.act(obs, env))
        stages.append(info["stage"])
        if info["success"]:
            break
    assert info["success"] and stages[-1] == 4 and [s for s in dict.fromkeys(stages)] == [0, 1, 2, 3, 4]
    assert env.stacked_count() == 2 and obs[-3:].tolist() == [1.0, 1.0, 1.0]
    blue, green, red = (env.item_pos(i) for i in range(3))
    assert abs(green[2] - blue[2] - 0.025) < 0.004 and abs(red[2] - green[2] - 0.025) < 0.004
    env.close()


def test_rgb_variant_sees_the_wrist_camera_not_the_objects_state():
    """`target_grasp_rgb` (`--obs-mode rgb`): the real arm's rgb layout (proprioception, the target's
    one-hot, then a (3, 128, 128) image in [0, 1]); seeded resets give the same frame; moving the
    arm changes it; the cubes' privileged state is not in the observation."""
    from harness.registry import task_name_for_obs_mode

    assert task_name_for_obs_mode("target_grasp", "rgb") == "target_grasp_rgb"
    task = get_task("target_grasp_rgb")
    env = task.make_env(10)
    try:
        assert env.obs_keys == ("ee_pos", "ee_rot", "gripper", "joint_angles", "task", "image")  # tasks/mycobot/env.py's order
        assert task.image_shape == (3, 128, 128) and env.image_offset == 3 + 6 + 1 + 6 + 3
        obs, _ = env.reset(seed=3)
        assert obs.shape == env.observation_space.shape == (env.image_offset + 3 * 128 * 128,)
        image = obs[env.image_offset :].reshape(task.image_shape)
        assert 0.0 <= image.min() and image.max() <= 1.0 and image.std() > 0.05  # a lit scene, not a blank frame
        np.testing.assert_array_equal(obs, env.reset(seed=3)[0])
        one_hot = obs[env.image_offset - 3 : env.image_offset]
        assert int(np.argmax(one_hot)) == env.target_index
        for _ in range(3):
            moved = env.step(np.array([0, 0, 1.0, 0, 0, 0, -1]))[0]  # up 10 mm a step: the cubes shrink in view
        assert np.abs(moved[env.image_offset :] - obs[env.image_offset :]).mean() > 0.005
        state = get_task("target_grasp").make_env(10)
        assert state.reset(seed=3)[0].shape[0] == env.image_offset + 5 * 3  # the state variant's extra: 3 cubes x 5
        state.close()
    finally:
        env.close()


def test_e2dt_runs_on_the_rgb_twin_through_the_cli(tmp_path):
    """Offline logs with the wrist image, the DT's image encoder and an evaluation, end to end."""
    import h5py

    from tests.cli_helpers import harness

    env = {"HARNESS_DATA_DIR": str(tmp_path / "data")}
    run = harness("run", "--method", "e2dt", "--task", "target_grasp", "--obs-mode", "rgb", "--budget", "smoke", "--results", str(tmp_path / "r"), "--workers", "1", env=env, timeout=400)
    assert run.returncode == 0, run.stdout + run.stderr
    summaries = list((tmp_path / "r").rglob("summary.json"))
    assert len(summaries) == 1 and summaries[0].parent.parts[-4] == "target_grasp_rgb"
    (logs,) = (tmp_path / "data" / "target_grasp_rgb").glob("*.hdf5")
    with h5py.File(logs) as f:
        assert sorted(f["data/demo_0/obs"]) == sorted(["ee_pos", "ee_rot", "gripper", "joint_angles", "task", "image"])
        assert f["data/demo_0/obs/image"].shape[1] == 3 * 128 * 128
