"""`SafeArm`: the only code that talks to a myCobot 280 (through pymycobot's `MyCobot280`).

Safety rules (tasks/mycobot/README.md):
- every commanded end-effector target is the previous target plus a capped delta (at most
  `step_mm` / `step_deg` per step), clipped to the workspace box (itself inside the vendor's
  envelope), so a target outside the box is never sent;
- a *measured* end-effector position outside the box by more than `breach_margin_mm`, an
  unreadable state (pymycobot returns -1 when the controller does not answer: a lost link), any
  exception or Ctrl-C during a command calls `stop()` — a software stop that holds the arm where it
  is — and raises `ArmStopped` with the reason. `release_all_servos` (which drops the arm) is
  never called anywhere;
- `home()` drives to the configured home pose at `home_speed` and waits until it is there.

One serial connection per port and process: the training and evaluation environments of a run
share it (`connect` counts references).
"""

from __future__ import annotations

import atexit
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from harness.errors import UserError
from tasks.mycobot.config import ArmConfig

HOME_GRIPPER_TOLERANCE = 10.0  # gripper value units: the reset also waits for the fingers to open


class ArmStopped(RuntimeError):
    """The arm was stopped for safety; the message says why (one line)."""


@dataclass
class ArmState:
    angles: np.ndarray  # 6 joint angles, degrees
    coords: np.ndarray  # x, y, z (mm), rx, ry, rz (deg)
    gripper: float  # gripper value 0-100 (100 open)


@dataclass
class RateKeeper:
    """Holds a fixed control period: `wait()` sleeps until the next tick; a late tick re-anchors."""

    hz: float
    tolerance: float = 0.5
    periods: list[float] = field(default_factory=list)
    overruns: int = 0
    _next: float | None = None
    _last: float | None = None

    def reset(self) -> None:
        self._next = self._last = None

    def wait(self) -> None:
        period = 1.0 / self.hz
        now = time.monotonic()
        if self._next is None:  # the first step after a reset returns at once and anchors the clock
            self._next = now
        elif now > self._next + self.tolerance * period:
            self.overruns += 1
            self._next = now
        else:
            time.sleep(max(0.0, self._next - now))
        now = time.monotonic()
        if self._last is not None:
            self.periods.append(now - self._last)
        self._last = now
        self._next += period


_LINKS: dict[str, list[Any]] = {}  # port -> [MyCobot280, reference count]


def _open_link(config: ArmConfig) -> Any:
    if config.port in _LINKS:
        _LINKS[config.port][1] += 1
        return _LINKS[config.port][0]
    try:
        from pymycobot import MyCobot280
    except ImportError:
        raise UserError("the real-robot tasks need pymycobot: pip install 'e2dt-harness[real]' (or pip install pymycobot)") from None
    try:
        robot = MyCobot280(config.port, str(config.baud), timeout=0.1)
    except Exception as exc:  # serial.SerialException and OSError: no such device, permission
        raise UserError(f"cannot open myCobot serial port {config.port!r} ({exc}); check the cable, the port in {config.source} and that you may read/write it (group dialout)") from None
    _LINKS[config.port] = [robot, 1]
    return robot


def _close_link(port: str) -> None:
    entry = _LINKS.get(port)
    if entry is None:
        return
    entry[1] -= 1
    if entry[1] <= 0:
        del _LINKS[port]
        try:
            entry[0].close()
        except Exception:
            pass


class SafeArm:
    """A connected myCobot 280 behind the safety rules of the module docstring."""

    def __init__(self, config: ArmConfig, configure: bool = True) -> None:
        """Connect and read the state; `configure` also switches the controller to fresh mode
        (what streaming needs; `--dry-run` leaves the controller as it is)."""
        self.config = config
        self.robot = _open_link(config)
        self._open = True
        self.rate = RateKeeper(config.control_hz, config.rate_tolerance)
        self.stop_reasons: list[str] = []
        self.target: np.ndarray | None = None
        self.gripper_command: float = float(config.gripper.open)
        self._sent_gripper: float | None = None
        atexit.register(self._stop_at_exit)
        try:
            self._start(configure)
        except BaseException:
            self.close()
            raise

    def _start(self, configure: bool) -> None:
        config = self.config
        state = self.read()
        if configure and int(self._call("get_fresh_mode")) != 1:
            self._call("set_fresh_mode", 1)  # always execute the latest command: streaming send_coords
            if int(self._call("get_fresh_mode")) != 1:
                self.stop(f"the controller on {config.port} did not enter fresh mode (set_fresh_mode(1))")
        self.target = state.coords.copy()

    # -- reading ---------------------------------------------------------------------------

    def read(self) -> ArmState:
        """The measured state; an unreadable one (lost link) stops and raises."""
        values = []
        for name, valid in (("get_angles", _is_six), ("get_coords", _is_six), ("get_gripper_value", _is_level)):
            value = self._call(name)
            if not valid(value):  # pymycobot returns -1 when three tries got no reply
                self.stop(f"lost the serial link to the myCobot on {self.config.port} (no valid reply to {name}: {value!r})")
            values.append(value)
        angles, coords, gripper = values
        return ArmState(np.asarray(angles, dtype=float), np.asarray(coords, dtype=float), float(gripper))

    def check_in_box(self, state: ArmState) -> None:
        margin = self.config.breach_margin_mm
        for axis, value in zip("xyz", state.coords[:3], strict=True):
            low, high = self.config.box()[axis]
            if not low - margin <= value <= high + margin:
                self.stop(f"workspace breach: measured {axis} = {value:.1f} mm is outside [{low}, {high}] by more than {margin} mm")

    # -- commanding ------------------------------------------------------------------------

    def command_delta(self, delta_unit: np.ndarray, gripper_unit: float) -> np.ndarray:
        """Move the target by `delta_unit` (six values in [-1, 1]: x, y, z, rx, ry, rz) scaled to
        step_mm / step_deg, clipped to the box; set the gripper from `gripper_unit` (-1 open,
        +1 closed). Returns the target sent (mm, deg)."""
        assert self.target is not None
        delta = np.clip(np.asarray(delta_unit, dtype=float), -1.0, 1.0)
        target = self.target.copy()
        target[:3] += delta[:3] * self.config.step_mm
        target[3:] = _wrap_deg(target[3:] + delta[3:] * self.config.step_deg)
        for i, axis in enumerate("xyz"):
            low, high = self.config.box()[axis]
            target[i] = float(np.clip(target[i], low, high))
        self.target = target
        self._call("send_coords", [round(float(v), 1) for v in target], int(self.config.speed))
        grip = self.config.gripper
        fraction = (float(np.clip(gripper_unit, -1.0, 1.0)) + 1.0) / 2.0
        self.gripper_command = grip.open + fraction * (grip.closed - grip.open)
        value = int(round(self.gripper_command))
        if self._sent_gripper is None or abs(value - self._sent_gripper) >= grip.deadband or value in (grip.open, grip.closed) and value != self._sent_gripper:
            self._call("set_gripper_value", value, int(grip.speed))
            self._sent_gripper = value
        return target

    def home(self) -> ArmState:
        """Drive to the home pose slowly (gripper open) and wait until within tolerance."""
        config = self.config
        self._call("set_gripper_value", int(config.gripper.open), int(config.gripper.speed))
        self._sent_gripper = config.gripper.open
        self.gripper_command = float(config.gripper.open)
        self._call("send_coords", list(config.home), int(config.home_speed))
        deadline = time.monotonic() + config.home_timeout_s
        while True:
            state = self.read()
            at_home = np.linalg.norm(state.coords[:3] - np.asarray(config.home[:3])) <= config.home_tolerance_mm
            if at_home and abs(state.gripper - config.gripper.open) <= HOME_GRIPPER_TOLERANCE:
                break
            if time.monotonic() > deadline:
                self.stop(
                    f"the arm did not reach the home pose {list(config.home)} with the gripper open within {config.home_timeout_s} s (at {np.round(state.coords, 1).tolist()}, gripper {state.gripper:.0f})"
                )
            time.sleep(0.05)
        self.target = np.asarray(config.home, dtype=float)
        self.rate.reset()
        return state

    def stop(self, reason: str) -> None:
        """Software stop (the arm holds its pose), then raise ArmStopped(reason)."""
        self.stop_reasons.append(reason)
        self._send_stop()
        raise ArmStopped(reason)

    def close(self) -> None:
        if self._open:
            self._open = False
            atexit.unregister(self._stop_at_exit)
            _close_link(self.config.port)

    # -- internals -------------------------------------------------------------------------

    @contextmanager
    def stop_on_failure(self, what: str) -> Iterator[None]:
        """Around work the arm depends on: Ctrl-C stops the arm and stays a KeyboardInterrupt; any
        other exception stops it and is re-raised as ArmStopped("<what>: <error>")."""
        try:
            yield
        except KeyboardInterrupt:
            self.stop_reasons.append("Ctrl-C")
            self._send_stop()
            raise
        except ArmStopped:
            raise
        except Exception as exc:
            self.stop(f"{what}: {type(exc).__name__}: {exc}")

    def _call(self, name: str, *args: Any) -> Any:
        """One pymycobot call, stopping the arm when it fails (`stop_on_failure`)."""
        with self.stop_on_failure(f"myCobot {name} failed on {self.config.port}"):
            return getattr(self.robot, name)(*args)

    def _send_stop(self) -> None:
        try:
            self.robot.stop()
        except Exception:
            pass  # the link may be gone; the arm's own fresh-mode target is at most one step away

    def _stop_at_exit(self) -> None:
        if self._open:
            self._send_stop()


def _is_six(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 6


def _is_level(value: Any) -> bool:
    return isinstance(value, int) and 0 <= value <= 255


def _wrap_deg(values: np.ndarray) -> np.ndarray:
    return (np.asarray(values) + 180.0) % 360.0 - 180.0
