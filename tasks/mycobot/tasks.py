"""The real-robot suite (paper Table II): High-Shelf Placement, Stacking and Target Grasping on an
Elephant Robotics myCobot 280 through pymycobot (tasks/mycobot/README.md). Each task is registered as
`<name>_real` (state observations) and `<name>_real_rgb` (plus the wrist camera's RGB image).

Importing this module imports neither pymycobot nor OpenCV; `check_available` says in one line
what is missing (pymycobot, the config file, the serial device, the task's calibrated poses).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

from harness.errors import UserError
from harness.task_api import ExpertPolicy, Task
from tasks.rgb_variant import register_with_rgb

REAL_IMAGE_SHAPE = (3, 128, 128)  # the paper's 128 x 128 image observations


class MyCobotTask(Task):
    suite = "real"
    single_instance = True  # one arm: one env, one process, one job at a time (harness/task_api.py)
    max_step_reward = 1.0  # as the twins: 1 on success, else stage / number of stages (tasks/mycobot/env.py)
    logic_name: str = ""  # the section under `tasks:` in the config
    logic_class: str = ""  # the class in tasks.mycobot.logic

    def _config(self) -> Any:
        from tasks.mycobot.config import load_config

        return load_config()

    def check_available(self) -> None:
        """The setup can run here and no safety stop is latched on the arm (stop_latch.py)."""
        from tasks.mycobot.stop_latch import refuse_if_latched

        config = self._check_setup()
        refuse_if_latched(config.port)

    def acknowledge_stop(self) -> str | None:
        from tasks.mycobot.stop_latch import acknowledge

        return acknowledge(self._config().port)

    def _check_setup(self) -> Any:
        """pymycobot, the config, the port and the task's settings (and camera); returns the config."""
        try:
            import pymycobot  # noqa: F401
        except ImportError:
            raise UserError(f"task {self.name!r} needs pymycobot: pip install 'e2dt-harness[real]' (or pip install pymycobot)") from None
        config = self._config()
        if "://" not in config.port and not Path(config.port).exists():
            raise UserError(f"task {self.name!r}: no myCobot at port {config.port!r} (from {config.source}); is the arm plugged in and powered? (ls /dev/ttyUSB* /dev/ttyACM*)")
        config.task_settings(self.logic_name)
        if self.image_shape is not None and config.camera is None:
            raise UserError(f"task {self.name!r} needs the wrist camera: set 'camera: {{device: 0}}' in {config.source}")
        return config

    def make_logic(self, config: Any) -> Any:
        from tasks.mycobot import logic

        return getattr(logic, self.logic_class)(config, config.task_settings(self.logic_name))

    def make_env(self, horizon: int, **options: Any) -> gym.Env:
        unknown = sorted(set(options) - {"operator", "announce"})
        if unknown:
            raise UserError(f"task {self.name!r}: unknown option(s) {unknown} (valid: announce, operator)")
        self.check_available()
        from tasks.mycobot.env import MyCobotEnv

        config = self._config()
        return MyCobotEnv(config, horizon, self.make_logic(config), self.image_shape, **options)

    def make_expert(self) -> ExpertPolicy:
        from tasks.mycobot.expert import WaypointExpert

        return WaypointExpert()

    def env_args(self, horizon: int) -> dict[str, Any]:
        from dataclasses import asdict

        config = asdict(self._config())
        return super().env_args(horizon) | {"robot": "myCobot 280 (pymycobot MyCobot280)", "config": config, "image_shape": self.image_shape}

    def dry_run(self, say: Callable[[str], None]) -> None:
        """Connect, read and print the arm's state; send no motion command (`harness run --dry-run`).
        A latched safety stop does not prevent it; it is printed."""
        self._check_setup()
        from tasks.mycobot.arm import SafeArm
        from tasks.mycobot.stop_latch import describe, latched

        config = self._config()
        self.make_logic(config)  # the task's settings parse
        arm = SafeArm(config, configure=False)
        try:
            state = arm.read()
            fresh = arm._call("get_fresh_mode")
        finally:
            arm.close()
        box = config.box()
        inside = all(box[a][0] <= v <= box[a][1] for a, v in zip("xyz", state.coords[:3], strict=True))
        say(
            f"{self.name}: myCobot on {config.port} ({config.source}): angles {state.angles.round(1).tolist()} deg, coords {state.coords.round(1).tolist()} mm/deg, gripper {state.gripper:.0f}, fresh mode {fresh}"
        )
        say(f"{self.name}: workspace box {box} mm; the end effector is {'inside' if inside else 'OUTSIDE'} it; home {list(config.home)}; nothing was moved")
        stop = latched(config.port)
        if stop is not None:
            say(f"{self.name}: LATCHED: the arm was {describe(stop)}; runs refuse until --acknowledge-stop")


@register_with_rgb("target_grasp_real", REAL_IMAGE_SHAPE)
class TargetGraspRealTask(MyCobotTask):
    """Grasp the target item among distractors, lift, rotate and hold it for a dwell time (myCobot 280)."""

    paper_name = "Target Grasp"
    logic_name = "target_grasp"
    logic_class = "TargetGraspLogic"
    stage_names = ("reach", "grasp", "rotate")
    default_horizon = 150  # 15 s at 10 Hz


@register_with_rgb("high_shelf_real", REAL_IMAGE_SHAPE)
class HighShelfRealTask(MyCobotTask):
    """Place an object onto an elevated shelf within a tight pose tolerance (myCobot 280)."""

    paper_name = "High-Shelf"
    logic_name = "high_shelf"
    logic_class = "HighShelfLogic"
    stage_names = ("reach", "grasp", "transport", "place")
    default_horizon = 200


@register_with_rgb("stacking_real", REAL_IMAGE_SHAPE)
class StackingRealTask(MyCobotTask):
    """Stack two or three blocks in order (myCobot 280)."""

    paper_name = "Stacking"
    logic_name = "stacking"
    logic_class = "StackingLogic"
    stage_names = ("reach", "grasp", "transport", "stacked")
    default_horizon = 300
