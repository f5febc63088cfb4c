"""The myCobot's safety model (tasks/mycobot/README.md, "Safety model"), each rule through pymycobot's
real serial code against the fake firmware (tests/fake_mycobot.py): one commander per arm, targets
tied to the measured pose, stops that latch and end the launch, a stop on every exit, a checked
homing approach, and a config whose every bad value is one line."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

pytest.importorskip("pymycobot")

from harness.errors import UserError  # noqa: E402
from harness.protocol.vector_evaluation import make_eval_vector_env  # noqa: E402
from harness.registry import get_task  # noqa: E402
from tasks.mycobot.arm import ArmStopped  # noqa: E402
from tasks.mycobot.config import load_config  # noqa: E402
from tasks.mycobot.stop_latch import latch_path  # noqa: E402
from tests import mycobot_setup  # noqa: E402
from tests.cli_helpers import ROOT, harness  # noqa: E402
from tests.fake_mycobot import RELEASE_ALL_SERVOS, SEND_COORDS, STOP, FakeMyCobot  # noqa: E402
from tests.mycobot_setup import HOME, write_config  # noqa: E402

arm_state_dir = mycobot_setup.arm_state_dir  # fixtures: the fake arm's config, each test's own locks and latches
arm_config = mycobot_setup.arm_config
env = mycobot_setup.env  # a target_grasp_real env on the fake arm
LEAD_MM = 30.0  # max_lead_mm's default


def _when(condition, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out waiting"
        time.sleep(0.01)


def _start_harness(*args: str, env: dict) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "harness.cli", *args], env=os.environ | {"HARNESS_QUIET": "1", "PYTHONPATH": str(ROOT)} | env,
        cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


# -- one commander per arm -------------------------------------------------------------------


def test_a_second_env_in_this_process_and_a_second_process_fail_at_connect(env, tmp_path):
    fake, _ = env
    with pytest.raises(UserError, match=f"already driven by pid {os.getpid()}") as error:
        make_eval_vector_env(get_task("target_grasp_real"), 40, 2, 1)  # what batched evaluation used to build
    assert "\n" not in str(error.value)
    commands = len(fake.commands)
    other = harness("data", "--task", "target_grasp_real", "--budget", "smoke", "--data-dir", str(tmp_path / "d"), env={}, timeout=120)
    assert other.returncode == 2, other.stdout + other.stderr
    lines = other.stderr.strip().splitlines()
    assert len(lines) == 1 and f"already driven by pid {os.getpid()}" in lines[0]
    assert len(fake.commands) == commands  # the second process never reached the arm


@pytest.mark.parametrize("args", [["--workers", "2"], ["--eval-workers", "2"], ["--launcher", "slurm"], ["--launcher", "ray"]])
def test_parallel_launches_of_a_real_task_are_refused_in_preflight(args, tmp_path):
    from typer.testing import CliRunner

    from harness import cli

    result = CliRunner().invoke(cli.app, ["run", "--method", "bc", "--task", "target_grasp_real", "--seeds", "0-2", "--budget", "smoke", "--results", str(tmp_path / "r"), *args])
    assert result.exit_code != 0 and "one process commands at a time" in str(result.exception) and "(valid: " in str(result.exception)
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("args", [["--workers", "2"], ["--launcher", "ray"]])
def test_parallel_sweeps_of_a_real_task_are_refused_in_preflight(args, tmp_path):
    result = harness("sweep", "--space", "bc_smoke_test", "--task", "target_grasp_real", "--results", str(tmp_path / "r"), *args, env={}, timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "one process commands at a time" in lines[0] and "(valid: " in lines[0]
    assert not (tmp_path / "r").exists()


# -- targets tied to the measured pose ----------------------------------------------------------


def test_a_blocked_arm_stops_on_tracking_error_with_the_target_within_the_lead(env):
    fake, environment = env
    environment.reset(seed=0)
    fake.block()  # something holds the arm: the measured pose stays put
    held = np.array(environment.arm.read().coords[:3])
    sent_before = len(fake.sent_coords)
    start = time.monotonic()
    with pytest.raises(ArmStopped, match="tracking error: the measured position .* for 1.[0-9] s"):
        for _ in range(500):
            environment.step(np.array([1, 0, 1, 0, 0, 0, -1.0]))
    assert 1.0 <= time.monotonic() - start < 3.0  # tracking_error_s 1.0
    leads = np.linalg.norm(np.array(fake.sent_coords[sent_before:])[:, :3] - held, axis=1)
    assert len(leads) > 20 and leads.max() <= LEAD_MM + 0.1  # no wind-up: the arm got 120 mm apart in 12 steps
    assert np.linalg.norm(environment.arm.target[:3] - environment.arm.measured.coords[:3]) <= LEAD_MM + 0.1
    assert fake.commands[-1] == STOP and RELEASE_ALL_SERVOS not in fake.commands


def test_a_non_finite_action_stops_the_arm_before_any_command(env):
    fake, environment = env
    environment.reset(seed=0)
    environment.step(np.zeros(7))
    target = environment.arm.target.copy()
    sent = len(fake.sent_coords)
    for bad in (np.array([np.nan, 0, 0, 0, 0, 0, 0]), np.array([0, 0, 0, 0, 0, 0, np.inf])):
        with pytest.raises(ArmStopped, match="non-finite action"):
            environment.step(bad)
        assert len(fake.sent_coords) == sent and fake.commands[-1] == STOP
        np.testing.assert_array_equal(environment.arm.target, target)  # the target stays finite, unchanged


# -- a stop latches and ends the launch -----------------------------------------------------------


def _knock_out_of_the_box_once_streaming(fake, results) -> tuple[threading.Thread, list[int]]:
    """A thread that, once the first run (its run folder exists) streams, knocks the arm out of
    the box; the list gets the index in fake.commands where it did."""
    knocked_at: list[int] = []

    def breach() -> None:
        _when(lambda: any(results.rglob("status.json")), timeout=180)
        sent = len(fake.sent_coords)
        _when(lambda: len(fake.sent_coords) > sent + 3, timeout=60)
        knocked_at.append(len(fake.commands))
        fake.set_coords([190.0, 0.0, 400.0, -180.0, 0.0, -45.0])

    knock = threading.Thread(target=breach, daemon=True)
    knock.start()
    return knock, knocked_at


def test_a_safety_stop_aborts_the_launch_and_the_next_run_refuses_until_acknowledged(arm_config, tmp_path):
    from typer.testing import CliRunner

    from harness import cli

    fake, _ = arm_config
    results = tmp_path / "r"
    knock, knocked_at = _knock_out_of_the_box_once_streaming(fake, results)
    run_args = ["run", "--method", "bc", "--task", "target_grasp_real", "--budget", "smoke", "--results", str(results)]
    run = harness(*run_args, "--seeds", "0-1", "--workers", "1", env={"HARNESS_DATA_DIR": str(tmp_path / "data")}, timeout=240)
    knock.join()
    assert run.returncode == 1, run.stdout + run.stderr
    output = " ".join(run.stdout.split())
    assert "safety stop" in output and "workspace breach" in output and "not started" in output, run.stdout
    first_stop = fake.commands.index(STOP, knocked_at[0])
    assert SEND_COORDS not in fake.commands[first_stop:]  # after the stop, no job touched the arm (the issue's: 328 send_coords)
    assert latch_path(fake.port).is_file()

    commands = len(fake.commands)
    os.environ["HARNESS_DATA_DIR"] = str(tmp_path / "data")
    try:
        again = CliRunner().invoke(cli.app, [*run_args, "--seeds", "2"])
        assert isinstance(again.exception, UserError) and len(fake.commands) == commands, again.output
        line = str(again.exception)
        assert "\n" not in line and "stopped for safety" in line and "--acknowledge-stop" in line, line
        # the fake keeps moving toward the next streamed target before the read: z is above the box (top 300), not exactly 400
        breach = re.search(r"workspace breach: measured z = (\d+\.\d) mm", line)
        assert breach is not None and float(breach.group(1)) > 300.0, line
        acknowledged = CliRunner().invoke(cli.app, [*run_args, "--seeds", "2", "--acknowledge-stop", "--dry-run"])
    finally:
        del os.environ["HARNESS_DATA_DIR"]
    assert acknowledged.exit_code == 0, acknowledged.output
    assert "acknowledged: the myCobot on" in acknowledged.output and "workspace breach" in acknowledged.output
    assert not latch_path(fake.port).exists()


def test_a_safety_stop_ends_a_sweep_and_the_next_sweep_refuses_until_acknowledged(arm_config, tmp_path):
    fake, _ = arm_config
    results = tmp_path / "r"
    knock, knocked_at = _knock_out_of_the_box_once_streaming(fake, results)
    sweep_args = ["sweep", "--space", "bc_smoke_test", "--task", "target_grasp_real", "--trials", "3", "--seeds-per-trial", "1", "--results", str(results)]
    sweep = harness(*sweep_args, env={"HARNESS_DATA_DIR": str(tmp_path / "data")}, timeout=240)
    knock.join()
    assert sweep.returncode == 1, sweep.stdout + sweep.stderr
    output = " ".join(sweep.stdout.split())
    assert "safety stop" in output and "workspace breach" in output and "no further trial ran" in output, sweep.stdout
    first_stop = fake.commands.index(STOP, knocked_at[0])
    assert SEND_COORDS not in fake.commands[first_stop:]  # no later trial touched the arm
    assert len(list(results.rglob("status.json"))) == 1  # one run of one trial: the sweep went no further
    commands = len(fake.commands)
    again = harness(*sweep_args, env={"HARNESS_DATA_DIR": str(tmp_path / "data")}, timeout=120)
    assert again.returncode == 2 and len(fake.commands) == commands, again.stdout + again.stderr
    lines = again.stderr.strip().splitlines()
    assert len(lines) == 1 and "stopped for safety" in lines[0] and "--acknowledge-stop" in lines[0]


# -- every exit stops the arm ---------------------------------------------------------------------


@pytest.mark.parametrize("command", ["data", "preflight"])
def test_sigterm_during_data_and_preflight_sends_stop(command, arm_config, tmp_path):
    fake, _ = arm_config
    env = {"HARNESS_DATA_DIR": str(tmp_path / "data")}
    args = ["data", "--task", "target_grasp_real", "--budget", "smoke"]
    if command == "preflight":  # no logs yet: pre-flight makes them on the arm
        args = ["run", "--method", "bc", "--task", "target_grasp_real", "--budget", "smoke", "--workers", "1", "--results", str(tmp_path / "r")]
    process = _start_harness(*args, env=env)
    try:
        _when(lambda: len(fake.sent_coords) > 10)
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 130, stderr  # an interruption, not death by signal (-15)
    last_motion = max(i for i, c in enumerate(fake.commands) if c == SEND_COORDS)
    assert STOP in fake.commands[last_motion:] and RELEASE_ALL_SERVOS not in fake.commands
    assert not latch_path(fake.port).exists()  # an operator's stop does not latch


def test_close_sends_a_stop(env):
    fake, environment = env
    environment.reset(seed=0)
    environment.step(np.zeros(7))
    environment.close()
    assert fake.commands[-1] == STOP


# -- homing -----------------------------------------------------------------------------------------


def test_homing_is_a_checked_straight_approach_and_leaving_the_box_stops_it(tmp_path, monkeypatch):
    start = [130.0, -120.0, 260.0, -180.0, 0.0, -45.0]  # inside the box, 150 mm from home
    with FakeMyCobot(start_coords=tuple(start)) as fake:
        monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(write_config(tmp_path / "c.yaml", fake.port)))
        config = load_config()
        environment = get_task("target_grasp_real").make_env(10, announce=lambda line: None)
        try:
            environment.reset(seed=0)
            path = np.array(fake.sent_coords)[:, :3]
            assert np.linalg.norm(path[-1] - HOME[:3]) < 0.2
            steps = np.linalg.norm(np.diff(np.vstack([start[:3], path]), axis=0), axis=1)
            assert steps.max() <= config.home_step_mm + 0.2  # streamed, one short step a period
            line = np.array(HOME[:3]) - start[:3]  # every target on the straight line to home
            off_line = np.linalg.norm(np.cross(path - start[:3], line), axis=1) / np.linalg.norm(line)
            assert off_line.max() < 0.2
            for _ in range(8):  # drive away from home (a teleport would be a joint jump, which stops the arm too)
                environment.step(np.array([-1, -1, 1, 0, 0, 0, -1.0]))
            sent = len(fake.sent_coords)
            threading.Thread(target=lambda: (_when(lambda: len(fake.sent_coords) > sent + 2), fake.set_coords([190.0, 0.0, 403.5, -180.0, 0.0, -45.0])), daemon=True).start()
            with pytest.raises(ArmStopped, match="workspace breach: measured z = ") as stopped:
                environment.reset(seed=1)  # the joint-interpolated reset reached z = 403.5 mm
            # measured at 403.5 mm, or a little lower when the next homing step was sent before the
            # reading (a loaded machine): either way far outside the box's 300 mm + 15 mm tolerance
            measured = float(re.search(r"measured z = ([\d.]+) mm", str(stopped.value)).group(1))
            assert 315.0 < measured <= 403.5
            assert fake.commands[-1] == STOP
            sent = len(fake.sent_coords)
            with pytest.raises(UserError, match="stopped for safety"):
                get_task("target_grasp_real").make_env(10, announce=lambda line: None)  # latched: refuses to connect
        finally:
            environment.close()
        latch_path(fake.port).unlink()
        fake.set_coords([190.0, 0.0, 403.5, -180.0, 0.0, -45.0])
        environment = get_task("target_grasp_real").make_env(10, announce=lambda line: None)
        try:  # starting outside the box: stops without driving
            with pytest.raises(ArmStopped, match="workspace breach"):
                environment.reset(seed=0)
            assert len(fake.sent_coords) == sent
        finally:
            environment.close()


# -- the config -----------------------------------------------------------------------------------


BAD_VALUES = {
    "workspace missing": ({"workspace": None}, "'workspace' is missing"),
    "workspace not a mapping": ({"workspace": [1, 2]}, "workspace \\[1, 2\\]: expected a mapping of x, y, z"),
    "workspace axis malformed": ({"workspace": {"x": 5, "y": [-100, 100], "z": [40, 300]}}, "workspace x 5: expected \\[low, high\\]"),
    "workspace axis missing": ({"workspace": {"x": [60, 250], "y": [-100, 100]}}, "workspace: missing \\['z'\\]"),
    "breach_margin_mm": ({"breach_margin_mm": 1e9}, "breach_margin_mm 1000000000.0: must be a finite number within \\(0.0, 50.0\\]"),
    "home_tolerance_mm": ({"home_tolerance_mm": 1e9}, "home_tolerance_mm 1000000000.0: must be"),
    "home_timeout_s": ({"home_timeout_s": float("inf")}, "home_timeout_s inf: must be"),
    "home rx NaN": ({"home": [190.0, 0.0, 150.0, float("nan"), 0.0, -45.0]}, "home \\[.*nan.*\\]: expected 6 finite numbers"),
    "home rx 1000": ({"home": [190.0, 0.0, 150.0, 1000.0, 0.0, -45.0]}, "home rx = 1000.0: must be within \\[-180, 180\\]"),
    "orientation limit": ({"orientation_limits_deg": {"rx": 30, "ry": 30, "rz": 0}}, "orientation_limits_deg rz 0: must be"),
    "orientation limits missing": ({"orientation_limits_deg": {"rx": 30}}, "orientation_limits_deg: missing"),
    "tracking vs lead": ({"tracking_error_mm": 40}, "tracking_error_mm 40: must be below max_lead_mm"),
    "tracking_error_s": ({"tracking_error_s": 0}, "tracking_error_s 0: must be"),
    "joint step": ({"max_joint_step_deg": 720}, "max_joint_step_deg 720: must be"),
    "a string": ({"speed": "fast"}, "speed 'fast': must be an integer within \\[1, 100\\]"),
    "a boolean": ({"home_step_mm": True}, "home_step_mm True: must be"),
    "gripper key": ({"gripper": {"opne": 100}}, "gripper: unknown \\['opne'\\]"),
    "home step": ({"home_step_mm": 31}, "home_step_mm 31: must be"),
}


def test_each_bad_config_value_is_one_line(tmp_path, monkeypatch):
    task = get_task("target_grasp_real")
    for name, (change, message) in BAD_VALUES.items():
        path = write_config(tmp_path / f"{name}.yaml", "/dev/null", **change)
        if change.get("workspace", 0) is None:  # the key left out, not null
            path.write_text(yaml.safe_dump({k: v for k, v in yaml.safe_load(path.read_text()).items() if k != "workspace"}))
        monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(path))
        with pytest.raises(UserError, match=message) as error:
            task.check_available()
        assert "\n" not in str(error.value), name
    run = harness("data", "--task", "target_grasp_real", "--budget", "smoke", env={"HARNESS_MYCOBOT_CONFIG": str(tmp_path / "home_timeout_s.yaml")}, timeout=120)
    assert run.returncode == 2 and run.stderr.strip().count("\n") == 0 and "home_timeout_s inf" in run.stderr, run.stderr
