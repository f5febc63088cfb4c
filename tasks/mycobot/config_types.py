"""The myCobot config's values (tasks/mycobot/config.py reads the file, tasks/mycobot/config_checks.py
checks it): the vendor's envelope, and the dataclasses the adapter reads (units: mm, degrees)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import UserError

EXAMPLE_CONFIG = Path(__file__).with_name("mycobot280.example.yaml")

# The vendor's specification of the myCobot 280's end-effector envelope (mm), as pymycobot 4.0.7
# also checks it (robot_info.RobotLimit "MyCobot280" coords_min / coords_max).
ENVELOPE_MM = {"x": (-281.45, 281.45), "y": (-281.45, 281.45), "z": (-70.0, 412.67)}
BAUD_RATES = (115200, 1000000)
ROTATION_AXES = ("rx", "ry", "rz")



@dataclass(frozen=True)
class GripperConfig:
    open: int = 100  # gripper value (0-100) sent for action -1
    closed: int = 0  # for action +1
    speed: int = 50
    holding_above: float = 8.0  # measured value above this while commanded closed: fingers stopped on an object
    deadband: int = 5  # a new gripper value is sent only when it differs this much from the last


@dataclass(frozen=True)
class CameraConfig:
    device: int | str  # OpenCV VideoCapture index or path/URL
    warmup_frames: int = 2


@dataclass(frozen=True)
class ArmConfig:
    port: str
    workspace: dict[str, tuple[float, float]]  # required: the box the end effector stays in
    baud: int = 115200
    control_hz: float = 10.0
    speed: int = 40  # send_coords speed (1-100) while streaming
    home: tuple[float, ...] = (150.0, -60.0, 250.0, -180.0, 0.0, -45.0)
    home_speed: int = 15
    home_step_mm: float = 3.0  # the homing approach streams targets this far apart (one per period)
    home_step_deg: float = 2.0
    home_timeout_s: float = 20.0
    home_tolerance_mm: float = 5.0
    breach_margin_mm: float = 15.0
    orientation_limits_deg: dict[str, float] = field(default_factory=lambda: {"rx": 30.0, "ry": 30.0, "rz": 90.0})  # from home's
    breach_margin_deg: float = 10.0
    step_mm: float = 10.0  # action 1.0 moves the target this far per step; also the per-step cap
    step_deg: float = 5.0
    max_lead_mm: float = 30.0  # a target is at most this far from the measured position
    max_lead_deg: float = 15.0
    tracking_error_mm: float = 20.0  # measured this far from the target ...
    tracking_error_s: float = 1.0  # ... for this long stops the arm (blocked, or not following)
    max_joint_step_deg: float = 30.0  # a joint turning more than this between two reads stops the arm
    rate_tolerance: float = 0.5  # a step that ends later than (1 + this) periods counts as an overrun
    gripper: GripperConfig = field(default_factory=GripperConfig)
    camera: CameraConfig | None = None
    tasks: dict[str, dict[str, Any]] = field(default_factory=dict)
    source: str = ""

    def box(self) -> dict[str, tuple[float, float]]:
        return {axis: tuple(map(float, self.workspace[axis])) for axis in ("x", "y", "z")}  # type: ignore[misc]

    def task_settings(self, task: str) -> dict[str, Any]:
        if task not in self.tasks:
            raise UserError(f"{self.source}: no 'tasks: {task}:' section (the calibrated object poses of that task; see {EXAMPLE_CONFIG.name})")
        return dict(self.tasks[task])
