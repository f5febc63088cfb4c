"""The checks of the myCobot config file (tasks/mycobot/config.py): `checked_values(raw, path)` turns
the parsed YAML into ArmConfig's keyword arguments, or raises a one-line UserError naming the
setting, the bad value and what is valid.

Every number must be a finite number (not a string, not a boolean, not NaN or infinity) within the
bounds below; counts and servo values must be integers. The bounds keep each safety value
meaningful: a margin, tolerance or timeout large enough to switch its check off is refused.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from harness.errors import UserError
from tasks.mycobot.config_types import BAUD_RATES, ENVELOPE_MM, ROTATION_AXES, ArmConfig, CameraConfig, GripperConfig

# setting: (low, high, low included, integer)
BOUNDS: dict[str, tuple[float, float, bool, bool]] = {
    "control_hz": (0.5, 50.0, True, False),
    "speed": (1, 100, True, True),
    "home_speed": (1, 100, True, True),
    "home_step_mm": (0.0, 30.0, False, False),
    "home_step_deg": (0.0, 15.0, False, False),
    "home_timeout_s": (0.0, 300.0, False, False),
    "home_tolerance_mm": (0.0, 20.0, False, False),
    "breach_margin_mm": (0.0, 50.0, False, False),
    "breach_margin_deg": (0.0, 45.0, False, False),
    "step_mm": (0.0, 30.0, False, False),
    "step_deg": (0.0, 15.0, False, False),
    "max_lead_mm": (0.0, 100.0, False, False),
    "max_lead_deg": (0.0, 45.0, False, False),
    "tracking_error_mm": (0.0, 100.0, False, False),
    "tracking_error_s": (0.0, 10.0, False, False),
    "max_joint_step_deg": (0.0, 90.0, False, False),
    "rate_tolerance": (0.0, 5.0, False, False),
}
GRIPPER_BOUNDS: dict[str, tuple[float, float, bool, bool]] = {
    "open": (0, 100, True, True),
    "closed": (0, 100, True, True),
    "speed": (1, 100, True, True),
    "holding_above": (0.0, 100.0, True, False),
    "deadband": (0, 100, True, True),
}
ORIENTATION_LIMIT = (0.0, 180.0, False, False)


def _fail(path: Path, message: str) -> UserError:
    return UserError(f"{path}: {message}")


def _range_text(low: float, high: float, low_included: bool) -> str:
    return f"{'[' if low_included else '('}{low}, {high}]"


def number(path: Path, name: str, value: Any, bounds: tuple[float, float, bool, bool]) -> float:
    """`value` as a finite number within `bounds`, or a one-line UserError."""
    low, high, low_included, integer = bounds
    kind = "an integer" if integer else "a finite number"
    ok = isinstance(value, int) if integer else isinstance(value, int | float)
    if isinstance(value, bool) or not ok or not math.isfinite(value) or not (low <= value if low_included else low < value) or value > high:
        raise _fail(path, f"{name} {value!r}: must be {kind} within {_range_text(low, high, low_included)}")
    return value


def _mapping(path: Path, name: str, value: Any, keys: tuple[str, ...], required: bool) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _fail(path, f"{name} {value!r}: expected a mapping of {', '.join(keys)}")
    unknown = sorted(set(value) - set(keys), key=str)
    missing = [k for k in keys if k not in value] if required else []
    if unknown or missing:
        raise _fail(path, f"{name}: {'unknown ' + str(unknown) if unknown else 'missing ' + str(missing)} (valid: {', '.join(keys)})")
    return value


def _workspace(path: Path, raw: Any) -> dict[str, tuple[float, float]]:
    box = _mapping(path, "workspace", raw, ("x", "y", "z"), required=True)
    out = {}
    for axis in ("x", "y", "z"):
        env_low, env_high = ENVELOPE_MM[axis]
        value = box[axis]
        pair = value if isinstance(value, list) and len(value) == 2 else None
        if pair is None or any(isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) for v in pair):
            raise _fail(path, f"workspace {axis} {value!r}: expected [low, high] in mm inside the arm's envelope [{env_low}, {env_high}]")
        low, high = float(pair[0]), float(pair[1])
        if not env_low <= low < high <= env_high:
            raise _fail(path, f"workspace {axis} [{low}, {high}]: must be an increasing range inside the arm's envelope [{env_low}, {env_high}] mm")
        out[axis] = (low, high)
    return out


def _home(path: Path, raw: Any, box: dict[str, tuple[float, float]]) -> tuple[float, ...]:
    if not isinstance(raw, list) or len(raw) != 6 or any(isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) for v in raw):
        raise _fail(path, f"home {raw!r}: expected 6 finite numbers [x, y, z, rx, ry, rz] (mm, deg)")
    home = tuple(float(v) for v in raw)
    for axis, value in zip("xyz", home[:3], strict=True):
        low, high = box[axis]
        if not low <= value <= high:
            raise _fail(path, f"home {axis} = {value} is outside the workspace box [{low}, {high}]")
    for axis, value in zip(ROTATION_AXES, home[3:], strict=True):
        if not -180.0 <= value <= 180.0:
            raise _fail(path, f"home {axis} = {value}: must be within [-180, 180] deg")
    return home


def _section(path: Path, name: str, raw: Any, cls: type, bounds: dict[str, tuple[float, float, bool, bool]]) -> dict[str, Any]:
    valid = tuple(f.name for f in fields(cls))
    required = tuple(f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING)
    section = _mapping(path, name, raw, valid, required=False)
    missing = [k for k in required if k not in section]
    if missing:
        raise _fail(path, f"{name}: missing {missing} (valid: {', '.join(valid)})")
    return {key: number(path, f"{name} {key}", value, bounds[key]) if key in bounds else value for key, value in section.items()}


def checked_values(raw: Any, path: Path) -> dict[str, Any]:
    """ArmConfig's keyword arguments from the parsed file (without `source`)."""
    if not isinstance(raw, dict):
        raise _fail(path, "expected a mapping of settings")
    known = tuple(f.name for f in fields(ArmConfig) if f.name != "source")
    unknown = sorted(set(raw) - set(known), key=str)
    if unknown:
        raise _fail(path, f"unknown setting(s) {unknown} (valid: {', '.join(sorted(known))})")
    if not isinstance(raw.get("port"), str) or not raw["port"]:
        raise _fail(path, f"'port' is {'missing' if 'port' not in raw else repr(raw['port'])} (e.g. /dev/ttyUSB0 or /dev/ttyACM0)")
    if "workspace" not in raw:
        raise _fail(path, "'workspace' is missing: the box [low, high] per axis x, y, z (mm) the end effector stays in, calibrated on your table (tasks/mycobot/README.md)")
    values: dict[str, Any] = {"port": raw["port"], "workspace": _workspace(path, raw["workspace"])}
    for name, bounds in BOUNDS.items():
        if name in raw:
            values[name] = number(path, name, raw[name], bounds)
    if "baud" in raw:
        if raw["baud"] not in BAUD_RATES or isinstance(raw["baud"], bool):
            raise _fail(path, f"baud {raw['baud']} (valid: {', '.join(map(str, BAUD_RATES))}; the myCobot 280 M5 uses 115200)")
        values["baud"] = int(raw["baud"])
    default_home = next(f.default for f in fields(ArmConfig) if f.name == "home")
    values["home"] = _home(path, raw.get("home", list(default_home)), values["workspace"])
    if "orientation_limits_deg" in raw:
        limits = _mapping(path, "orientation_limits_deg", raw["orientation_limits_deg"], ROTATION_AXES, required=True)
        values["orientation_limits_deg"] = {axis: float(number(path, f"orientation_limits_deg {axis}", limits[axis], ORIENTATION_LIMIT)) for axis in ROTATION_AXES}
    values["gripper"] = GripperConfig(**_section(path, "gripper", raw.get("gripper") or {}, GripperConfig, GRIPPER_BOUNDS))
    if raw.get("camera"):
        camera = _section(path, "camera", raw["camera"], CameraConfig, {"warmup_frames": (0, 100, True, True)})
        if isinstance(camera["device"], bool) or not isinstance(camera["device"], int | str):
            raise _fail(path, f"camera device {camera['device']!r}: expected a camera index (0) or a path/URL")
        values["camera"] = CameraConfig(**camera)
    tasks = raw.get("tasks") or {}
    if not isinstance(tasks, dict) or not all(isinstance(v, dict) for v in tasks.values()):
        raise _fail(path, "tasks: expected a mapping of task name -> its settings (see the example config)")
    values["tasks"] = tasks
    _check_relations(path, values)
    return values


def _check_relations(path: Path, values: dict[str, Any]) -> None:
    """Bounds between settings: the homing step within the streaming step, and a tracking error
    the lead limit can reach (else a blocked arm would never trip it)."""
    get = lambda name: values.get(name, next(f.default for f in fields(ArmConfig) if f.name == name))  # noqa: E731
    for small, large in (("home_step_mm", "step_mm"), ("home_step_deg", "step_deg")):
        if get(small) > get(large):
            raise _fail(path, f"{small} {get(small)}: must be at most {large} ({get(large)})")
    if get("tracking_error_mm") >= get("max_lead_mm"):
        raise _fail(path, f"tracking_error_mm {get('tracking_error_mm')}: must be below max_lead_mm ({get('max_lead_mm')}), which bounds how far a target leads the measured position")
