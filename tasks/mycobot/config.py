"""The myCobot 280 configuration a lab edits (tasks/mycobot/README.md): port, rates, workspace box, caps,
home pose, gripper, camera and the calibrated object poses of each real task. Nothing about the
arm is hard-coded in the adapter; every value comes from this file (units: mm, degrees).

The file is `$HARNESS_MYCOBOT_CONFIG`, else `mycobot280.yaml` in the working directory; a
commented example is `tasks/mycobot/mycobot280.example.yaml`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from harness.errors import UserError

CONFIG_ENV = "HARNESS_MYCOBOT_CONFIG"
DEFAULT_CONFIG = "mycobot280.yaml"
EXAMPLE_CONFIG = Path(__file__).with_name("mycobot280.example.yaml")

# The vendor's specification of the myCobot 280's end-effector envelope (mm), as pymycobot 4.0.7
# also checks it (robot_info.RobotLimit "MyCobot280" coords_min / coords_max).
ENVELOPE_MM = {"x": (-281.45, 281.45), "y": (-281.45, 281.45), "z": (-70.0, 412.67)}
BAUD_RATES = (115200, 1000000)


def config_path() -> Path:
    return Path(os.environ.get(CONFIG_ENV) or DEFAULT_CONFIG)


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
    baud: int = 115200
    control_hz: float = 10.0
    speed: int = 40  # send_coords speed (1-100) while streaming
    home: tuple[float, ...] = (150.0, -60.0, 250.0, -180.0, 0.0, -45.0)
    home_speed: int = 15
    home_timeout_s: float = 20.0
    home_tolerance_mm: float = 5.0
    workspace: dict[str, tuple[float, float]] = field(default_factory=lambda: dict(ENVELOPE_MM))
    breach_margin_mm: float = 15.0
    step_mm: float = 10.0  # action 1.0 moves the target this far per step; also the per-step cap
    step_deg: float = 5.0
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


def _fail(path: Path, message: str) -> UserError:
    return UserError(f"{path}: {message}")


def load_config(path: Path | None = None) -> ArmConfig:
    """Read and check the config; every problem is a one-line UserError naming the value."""
    path = path or config_path()
    if not path.is_file():
        raise UserError(f"myCobot config {path} not found: copy {EXAMPLE_CONFIG} there (or set ${CONFIG_ENV}) and edit port, workspace and object poses")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise _fail(path, f"not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise _fail(path, "expected a mapping of settings")
    known = set(ArmConfig.__dataclass_fields__) - {"source"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise _fail(path, f"unknown setting(s) {unknown} (valid: {', '.join(sorted(known))})")
    if "port" not in raw:
        raise _fail(path, "'port' is missing (e.g. /dev/ttyUSB0 or /dev/ttyACM0)")
    values = dict(raw)
    values["gripper"] = GripperConfig(**(raw.get("gripper") or {}))
    values["camera"] = CameraConfig(**raw["camera"]) if raw.get("camera") else None
    if "home" in raw:
        values["home"] = tuple(float(v) for v in raw["home"])
    values["workspace"] = {axis: tuple(float(v) for v in (raw.get("workspace") or {}).get(axis, ENVELOPE_MM[axis])) for axis in ("x", "y", "z")}
    config = ArmConfig(**values, source=str(path))
    _check(config, path)
    return config


def _check(config: ArmConfig, path: Path) -> None:
    if int(config.baud) not in BAUD_RATES:
        raise _fail(path, f"baud {config.baud} (valid: {', '.join(map(str, BAUD_RATES))}; the myCobot 280 M5 uses 115200)")
    if not 0.5 <= config.control_hz <= 50:
        raise _fail(path, f"control_hz {config.control_hz}: must be within 0.5..50")
    for name in ("speed", "home_speed"):
        if not 1 <= int(getattr(config, name)) <= 100:
            raise _fail(path, f"{name} {getattr(config, name)}: must be within 1..100")
    if len(config.home) != 6:
        raise _fail(path, f"home {list(config.home)}: expected 6 values [x, y, z, rx, ry, rz] (mm, deg)")
    for axis, (low, high) in config.box().items():
        env_low, env_high = ENVELOPE_MM[axis]
        if not env_low <= low < high <= env_high:
            raise _fail(path, f"workspace {axis} [{low}, {high}]: must be an increasing range inside the arm's envelope [{env_low}, {env_high}] mm")
    for axis, value in zip("xyz", config.home[:3], strict=True):
        low, high = config.box()[axis]
        if not low <= value <= high:
            raise _fail(path, f"home {axis} = {value} is outside the workspace box [{low}, {high}]")
    if not 0 < config.step_mm <= 30 or not 0 < config.step_deg <= 15:
        raise _fail(path, f"step_mm {config.step_mm} / step_deg {config.step_deg}: must be within (0, 30] mm and (0, 15] deg per step")
    if config.breach_margin_mm <= 0:
        raise _fail(path, f"breach_margin_mm {config.breach_margin_mm}: must be > 0")
    grip = config.gripper
    if not (0 <= grip.closed <= 100 and 0 <= grip.open <= 100 and 1 <= grip.speed <= 100):
        raise _fail(path, f"gripper open/closed {grip.open}/{grip.closed} must be within 0..100, speed {grip.speed} within 1..100")
