"""The myCobot 280 adapter through its real serial path: pymycobot's MyCobot280 talks to a fake
firmware on a pseudo-terminal (tests/fake_mycobot.py), so the frames, replies and timeouts are
pymycobot's own. Each connection costs pymycobot's 1.5 s start-up sleep, so tests share one where
they leave the arm intact."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymycobot")

from harness.errors import UserError  # noqa: E402
from harness.registry import get_task  # noqa: E402
from tasks.mycobot.arm import ArmStopped  # noqa: E402
from tasks.mycobot.config import ENVELOPE_MM, load_config  # noqa: E402
from tests import mycobot_setup  # noqa: E402
from tests.cli_helpers import harness  # noqa: E402
from tests.fake_mycobot import GET_COORDS, RELEASE_ALL_SERVOS, SEND_COORDS, SET_FRESH_MODE, SET_GRIPPER_VALUE, STOP, FakeMyCobot  # noqa: E402
from tests.mycobot_setup import HOME, write_config  # noqa: E402

arm_state_dir = mycobot_setup.arm_state_dir  # fixtures: the fake arm's config, each test's own locks and latches
arm_config = mycobot_setup.arm_config
env = mycobot_setup.env  # a target_grasp_real env on the fake arm

def test_limits_clip_streamed_targets_and_the_loop_holds_its_rate(env):
    fake, environment = env
    box = load_config().box()
    environment.reset(seed=0)
    assert fake.commands.count(SET_FRESH_MODE) == 0  # the fake starts in fresh mode: not re-sent
    sent_before = len(fake.sent_coords)
    # (three axes at once advance ~17 mm a step: the target leads the measured position by at most max_lead_mm)
    actions = [np.array([1, 1, 1, 1, 0, 1, 1.0])] * 12 + [np.array([-1, -1, -1, 0, 0, 0, -1.0])] * 24
    start = time.monotonic()
    for action in actions:
        environment.step(action * 5)  # out-of-range actions are clipped to [-1, 1] first
    elapsed = time.monotonic() - start
    sent = np.array(fake.sent_coords[sent_before:])
    assert len(sent) == len(actions)
    for i, axis in enumerate("xyz"):
        assert sent[:, i].min() >= box[axis][0] and sent[:, i].max() <= box[axis][1]
        assert box[axis][0] >= ENVELOPE_MM[axis][0] and box[axis][1] <= ENVELOPE_MM[axis][1]
    assert sent[:, 2].max() == box["z"][1] and sent[:, 2].min() == box["z"][0]  # pushed to both faces
    steps = np.abs(np.diff(np.vstack([HOME, sent])[:, :3], axis=0))
    assert steps.max() <= 30.0 + 1e-6  # the per-step cap (step_mm)
    # 50 Hz: every step returns one 20 ms period after the previous one (tolerances allow for a
    # loaded CI machine: the median period within 3 ms, at most two late ticks)
    periods = np.array(environment.arm.rate.periods)
    assert periods[0] < 0.02 + 0.015, periods[:3]  # the first period after the reset is one period too, not two (40 ms): below the midway (30.5 ms seen on a loaded machine)
    assert abs(float(np.median(periods)) - 0.02) < 0.003 and environment.arm.rate.overruns <= 2, (np.median(periods), environment.arm.rate.overruns)
    assert (len(actions) - 1) * 0.02 - 0.005 <= elapsed < len(actions) * 0.02 + 0.25  # the first step returns at once
    assert RELEASE_ALL_SERVOS not in fake.commands


def test_expert_grasps_the_observed_target_and_the_detector_sees_it(env):
    fake, environment = env
    task = get_task("target_grasp_real")
    expert = task.make_expert()
    targets = set()
    for seed in (0, 1, 2, 3):
        obs, info = environment.reset(seed=seed)
        logic = environment.logic
        targets.add(logic.target)
        assert obs[16 : 16 + 3].tolist() == np.eye(3)[logic.target].tolist()  # the target's one-hot
        expert.reset(environment, np.random.default_rng(seed))
        stages, success = [], False
        for _ in range(60):
            obs, reward, _, truncated, info = environment.step(expert.act(obs, environment))
            stages.append(info["stage"])
            success |= info["success"]
            if success:
                break
        assert success and stages[-1] == 2 and 1 in stages, (stages, environment.state)
        assert np.linalg.norm(logic.grasp.xyz[:2] - logic.items[logic.target][:2]) < 5
    assert len(targets) > 1  # the seed draws the target
    # the detector needs the target: grasping a distractor lifts and turns but never succeeds
    environment.reset(seed=0)
    logic = environment.logic
    logic.target = (logic.target + 1) % 3
    wrong = logic.waypoints()
    logic.target = (logic.target - 1) % 3
    expert.waypoints, expert.index, expert.settle = wrong, 0, 0
    infos = [environment.step(expert.act(None, environment))[4] for _ in range(40)]
    assert max(i["stage"] for i in infos) == 2 and not any(i["success"] for i in infos)


def test_high_shelf_stages_follow_the_expert_and_success_is_the_operators_key(arm_config):
    from tasks.mycobot.env import OperatorSignal

    read_end, write_end = os.pipe()
    with os.fdopen(read_end) as keys:
        environment = get_task("high_shelf_real").make_env(60, announce=lambda line: None, operator=OperatorSignal(keys))
        try:
            obs, _ = environment.reset(seed=0)
            expert = get_task("high_shelf_real").make_expert()
            expert.reset(environment, np.random.default_rng(0))
            infos = []
            for _ in range(60):
                obs, _, _, _, info = environment.step(expert.act(obs, environment))
                infos.append(info)
                if info["stage"] == 3 and not environment.episode_operator_marks:
                    os.write(write_end, b"s\n")  # the operator sees it on the shelf
            stages = [i["stage"] for i in infos]
            assert stages[0] == 0 and {1, 2, 3} <= set(stages) and stages[-1] == 3
            first_mark = environment.episode_operator_marks[0]
            assert all(i["operator"] for i in infos) and not any(i["success"] for i in infos[: first_mark - 1]) and infos[-1]["success"]
        finally:
            environment.close()
            os.close(write_end)


def test_workspace_breach_stops_and_never_releases_the_servos(env):
    fake, environment = env
    environment.reset(seed=0)
    environment.step(np.zeros(7))
    fake.set_coords([190.0, 0.0, 400.0, -180.0, 0.0, -45.0])  # measured z far above the box (z <= 300)
    with pytest.raises(ArmStopped, match="workspace breach: measured z = 3[0-9][0-9]"):
        environment.step(np.zeros(7))
    assert fake.commands[-1] == STOP
    assert RELEASE_ALL_SERVOS not in fake.commands


def test_a_dropped_link_stops_cleanly(env):
    fake, environment = env
    environment.reset(seed=0)
    environment.step(np.zeros(7))
    fake.drop_link()  # the controller stops answering (pymycobot retries 3 x 0.5 s, then returns -1)
    with pytest.raises(ArmStopped, match="lost the serial link"):
        environment.step(np.zeros(7))
    assert fake.commands[-1] == STOP  # the stop was still sent
    assert RELEASE_ALL_SERVOS not in fake.commands


def test_a_closed_port_and_ctrl_c_stop_the_arm(arm_config):
    fake, _ = arm_config
    task = get_task("target_grasp_real")
    environment = task.make_env(40, announce=lambda line: None)
    environment.reset(seed=0)
    environment.arm.rate.hz = 2.0  # a 0.5 s period, so SIGINT lands in the loop's wait
    environment.step(np.zeros(7))
    timer = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    stops = fake.commands.count(STOP)
    with pytest.raises(KeyboardInterrupt):
        environment.step(np.zeros(7))
    timer.join()
    assert fake.commands.count(STOP) == stops + 1 and environment.arm.stop_reasons == ["Ctrl-C"]
    os.close(fake.master)  # the USB cable is pulled: the serial port errors
    fake._closed = True
    with pytest.raises(ArmStopped, match="failed on|lost the serial link"):
        environment.step(np.zeros(7))
    environment.close()
    assert RELEASE_ALL_SERVOS not in fake.commands


def test_fresh_mode_is_set_when_off(tmp_path, monkeypatch):
    with FakeMyCobot(start_coords=tuple(HOME), fresh_mode=0) as fake:
        monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(write_config(tmp_path / "c.yaml", fake.port)))
        environment = get_task("stacking_real").make_env(10, announce=lambda line: None)
        environment.close()
        assert fake.fresh_mode == 1 and SET_FRESH_MODE in fake.commands


def test_config_errors_are_one_line(tmp_path, monkeypatch):
    task = get_task("target_grasp_real")
    monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(tmp_path / "none.yaml"))
    with pytest.raises(UserError, match="none.yaml not found: copy .*mycobot280.example.yaml"):
        task.check_available()
    cases = {
        "workspace": ({"workspace": {"x": [60, 400], "y": [-100, 100], "z": [40, 300]}}, "workspace x \\[60.0, 400.0\\]: must be an increasing range inside the arm's envelope"),
        "port": ({"port": str(tmp_path / "ttyUSB9")}, "no myCobot at port"),
        "baud": ({"baud": 9600}, "baud 9600 \\(valid: 115200, 1000000"),
        "unknown": ({"sped": 3}, "unknown setting\\(s\\) \\['sped'\\]"),
    }
    for name, (change, message) in cases.items():
        path = write_config(tmp_path / f"{name}.yaml", **({"port": "/dev/null"} | change))
        monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(path))
        with pytest.raises(UserError, match=message) as error:
            task.check_available()
        assert "\n" not in str(error.value)


def test_dry_run_connects_reads_and_moves_nothing(arm_config, tmp_path):
    from typer.testing import CliRunner

    from harness import cli

    fake, _ = arm_config
    result = CliRunner().invoke(cli.app, ["run", "--method", "bc", "--task", "target_grasp_real", "--budget", "smoke", "--results", str(tmp_path / "r"), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "target_grasp_real: myCobot on" in result.output and "nothing was moved" in result.output
    assert GET_COORDS in fake.commands and not {SEND_COORDS, SET_GRIPPER_VALUE, SET_FRESH_MODE, STOP, RELEASE_ALL_SERVOS} & set(fake.commands)


def test_harness_runs_bc_against_the_fake_arm(arm_config, tmp_path):
    fake, path = arm_config
    env = {"HARNESS_MYCOBOT_CONFIG": str(path), "HARNESS_DATA_DIR": str(tmp_path / "data")}
    run = harness("run", "--method", "bc", "--task", "target_grasp_real", "--budget", "smoke", "--results", str(tmp_path / "r"), "--workers", "1", env=env, timeout=240)
    assert run.returncode == 0, run.stdout + run.stderr
    summaries = list((tmp_path / "r").rglob("summary.json"))
    assert len(summaries) == 1 and (summaries[0].parent / "eval.csv").is_file()
    logs = list((tmp_path / "data" / "target_grasp_real").glob("*.hdf5"))
    assert len(logs) == 1
    import h5py

    with h5py.File(logs[0]) as f:
        assert sorted(f["data/demo_0/obs"]) == ["ee_pos", "ee_rot", "gripper", "joint_angles", "task"]
        assert json.loads(f["data"].attrs["env_args"])["suite"] == "real"
    assert RELEASE_ALL_SERVOS not in fake.commands
    # every environment is closed with a stop: the last command after the last motion is one
    last_motion = max(i for i, c in enumerate(fake.commands) if c == SEND_COORDS)
    assert STOP in fake.commands[last_motion:]
    # bc's batched evaluation went through the run's one env: one commander, so the streamed
    # targets form one trajectory (the issue's run streamed 96 jumps over 52 mm: two envs'
    # targets alternating); the longest possible step is sqrt(3) x step_mm (30 mm per axis)
    jumps = np.linalg.norm(np.diff(np.array(fake.sent_coords)[:, :3], axis=0), axis=1)
    assert len(jumps) > 200 and jumps.max() <= np.sqrt(3) * 30 + 0.2, np.sort(jumps)[-5:]


def _write_video(path: Path, rgb_colours: list[tuple[int, int, int]]) -> None:
    """A short MJPG video, one solid colour per frame: a camera OpenCV opens like a device."""
    import cv2

    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (64, 48))
    assert writer.isOpened()
    for r, g, b in rgb_colours:
        writer.write(np.full((48, 64, 3), (b, g, r), dtype=np.uint8))  # OpenCV frames are BGR
    writer.release()


def test_rgb_variant_reads_the_wrist_camera_through_opencv_and_a_lost_camera_stops_the_arm(tmp_path, monkeypatch):
    """`target_grasp_real_rgb` with `camera: {device: <video file>}`: OpenCV's VideoCapture gives
    each step's frame, resized to (3, 128, 128) RGB in [0, 1]; when it has no frame left (an
    unplugged camera) the arm gets a stop (never release_all_servos) and the step raises ArmStopped."""
    pytest.importorskip("cv2")
    colours = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 0, 0)]
    video = tmp_path / "wrist.avi"
    _write_video(video, colours)
    fake = FakeMyCobot(start_coords=tuple(HOME))
    try:
        path = write_config(tmp_path / "mycobot280.yaml", fake.port, camera={"device": str(video), "warmup_frames": 0})
        monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(path))
        task = get_task("target_grasp_real_rgb")
        environment = task.make_env(40, announce=lambda line: None)
        try:
            assert environment.obs_keys[-1] == "image" and task.image_shape == (3, 128, 128)
            frames = [environment.reset(seed=0)[0]]
            frames += [environment.step(np.zeros(7))[0] for _ in colours[1:]]
            for obs, colour in zip(frames, colours, strict=True):
                image = obs[environment.image_offset :].reshape(task.image_shape)
                assert 0.0 <= image.min() and image.max() <= 1.0
                np.testing.assert_allclose(image.mean(axis=(1, 2)), np.array(colour) / 255.0, atol=0.08)  # MJPG is lossy
            with pytest.raises(ArmStopped, match="wrist camera failed"):
                environment.step(np.zeros(7))
            assert STOP in fake.commands and RELEASE_ALL_SERVOS not in fake.commands
        finally:
            environment.close()
    finally:
        fake.close()
