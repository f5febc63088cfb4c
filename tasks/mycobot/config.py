"""The myCobot 280 configuration a lab edits (tasks/mycobot/README.md): port, rates, workspace box, caps,
home pose, gripper, camera and the calibrated object poses of each real task. Nothing about the
arm is hard-coded in the adapter; every value comes from this file (units: mm, degrees).

The file is `$HARNESS_MYCOBOT_CONFIG`, else `mycobot280.yaml` in the working directory; a
commented example is `tasks/mycobot/mycobot280.example.yaml`. Every value is checked when it is
read (tasks/mycobot/config_checks.py): each number finite and within its bounds, the workspace box
given, inside the vendor's envelope, the home pose inside it; any mistake is one line naming the
value and what is valid (UserError, exit 2).
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from harness.errors import UserError
from tasks.mycobot.config_checks import checked_values
from tasks.mycobot.config_types import BAUD_RATES, ENVELOPE_MM, EXAMPLE_CONFIG, ROTATION_AXES, ArmConfig, CameraConfig, GripperConfig

__all__ = ["BAUD_RATES", "CONFIG_ENV", "ENVELOPE_MM", "EXAMPLE_CONFIG", "ROTATION_AXES", "ArmConfig", "CameraConfig", "GripperConfig", "config_path", "load_config"]

CONFIG_ENV = "HARNESS_MYCOBOT_CONFIG"
DEFAULT_CONFIG = "mycobot280.yaml"


def config_path() -> Path:
    return Path(os.environ.get(CONFIG_ENV) or DEFAULT_CONFIG)


def load_config(path: Path | None = None) -> ArmConfig:
    """Read and check the config; every problem is a one-line UserError naming the value."""
    path = path or config_path()
    if not path.is_file():
        raise UserError(f"myCobot config {path} not found: copy {EXAMPLE_CONFIG} there (or set ${CONFIG_ENV}) and edit port, workspace and object poses")
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise UserError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    return ArmConfig(**checked_values(raw, path), source=str(path))
