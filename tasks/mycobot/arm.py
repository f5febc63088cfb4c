"""`SafeArm`: the only code that talks to a myCobot 280 (through pymycobot's `MyCobot280`).

Safety rules (tasks/mycobot/README.md, "Safety model"):
- one commander per arm: connecting takes the port's exclusive lock (tasks/mycobot/port_lock.py),
  so a second process or a second `SafeArm` in this one fails at connect, and refuses while a
  safety stop is latched (tasks/mycobot/stop_latch.py);
- every commanded end-effector target is the previous target plus a capped delta (at most
  `step_mm` / `step_deg` per step), clipped to the workspace box and the orientation limits, and
  at most `max_lead_mm` / `max_lead_deg` from the *measured* pose (tasks/mycobot/target_rule.py),
  so a target outside the box is never sent and a blocked arm cannot wind the target up;
- a non-finite action, a *measured* pose outside the box by more than `breach_margin_mm` (or the
  orientation limits by more than `breach_margin_deg`), a joint turning more than
  `max_joint_step_deg` between two reads, a tracking error above `tracking_error_mm` for longer
  than `tracking_error_s`, an unreadable state (pymycobot returns -1 when the controller does not
  answer: a lost link) or any exception during a command calls `stop()` — a software stop that
  holds the arm where it is —, latches the stop and raises `ArmStopped` with the reason;
- Ctrl-C, SIGTERM or SIGHUP while the port is open (tasks/mycobot/exit_guard.py), `close()` and
  the interpreter's exit send a stop too; `release_all_servos` (which drops the arm) is never
  called anywhere;
- `home()` approaches the home pose along a straight line inside the box, streamed at
  `home_step_mm` per control period, every read checked as during a step, within `home_timeout_s`.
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
from harness.task_api import HardwareStopped
from tasks.mycobot import exit_guard, stop_latch
from tasks.mycobot.config_types import ArmConfig
from tasks.mycobot.port_lock import PortLock
from tasks.mycobot.target_rule import approach_delta, box_bounds, next_target, wrap_deg

HOME_GRIPPER_TOLERANCE = 10.0  # gripper value units: the reset also waits for the fingers to open


class ArmStopped(HardwareStopped):
    """The arm was stopped for safety; the message says why (one line). The stop is latched."""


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


def _open_link(config: ArmConfig) -> Any:
    try:
        from pymycobot import MyCobot280
    except ImportError:
        raise UserError("the real-robot tasks need pymycobot: pip install 'e2dt-harness[real]' (or pip install pymycobot)") from None
    try:
        return MyCobot280(config.port, str(config.baud), timeout=0.1)
    except Exception as exc:  # serial.SerialException and OSError: no such device, permission
        raise UserError(f"cannot open myCobot serial port {config.port!r} ({exc}); check the cable, the port in {config.source} and that you may read/write it (group dialout)") from None


class SafeArm:
    """A connected myCobot 280 behind the safety rules of the module docstring."""

    def __init__(self, config: ArmConfig, configure: bool = True) -> None:
        """Connect and read the state; `configure` also switches the controller to fresh mode
        (what streaming needs). `configure=False` is the read-only connection of `--dry-run`: it
        sends no command that moves or stops the arm and works while a stop is latched."""
        self.config = config
        self.read_only = not configure
        if configure:
            stop_latch.refuse_if_latched(config.port)
        self._lock = PortLock(config.port)
        exit_guard.acquire()  # from before the port opens: a signal now stops the arm on its way out
        self._open = True
        self.rate = RateKeeper(config.control_hz, config.rate_tolerance)
        self.stop_reasons: list[str] = []
        self.target: np.ndarray | None = None
        self.measured: ArmState | None = None
        self._previous_measured: ArmState | None = None
        self.gripper_command: float = float(config.gripper.open)
        self._sent_gripper: float | None = None
        self._lagging_since: float | None = None
        self.robot: Any = None
        atexit.register(self._stop_at_exit)
        try:
            self.robot = _open_link(config)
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
        state = ArmState(np.asarray(angles, dtype=float), np.asarray(coords, dtype=float), float(gripper))
        self._previous_measured, self.measured = self.measured, state
        return state

    def check_pose(self, state: ArmState) -> None:
        """The measured pose within the workspace box (+ breach_margin_mm) and the orientation
        limits (+ breach_margin_deg), no joint turned more than max_joint_step_deg since the
        previous read, and the arm following the commanded target; else stop."""
        margin = self.config.breach_margin_mm
        for axis, value in zip("xyz", state.coords[:3], strict=True):
            low, high = self.config.box()[axis]
            if not low - margin <= value <= high + margin:
                self.stop(f"workspace breach: measured {axis} = {value:.1f} mm is outside [{low}, {high}] by more than {margin} mm")
        deviation = wrap_deg(state.coords[3:] - np.asarray(self.config.home[3:]))
        for axis, value, measured in zip(("rx", "ry", "rz"), deviation, state.coords[3:], strict=True):
            limit = self.config.orientation_limits_deg[axis] + self.config.breach_margin_deg
            if abs(value) > limit:
                self.stop(f"orientation breach: measured {axis} = {measured:.1f} deg is {value:+.1f} deg from home's, beyond the limit {self.config.orientation_limits_deg[axis]} + {self.config.breach_margin_deg} deg")
        previous = self._previous_measured
        if previous is not None:
            turned = np.abs(state.angles - previous.angles)
            joint = int(np.argmax(turned))
            if turned[joint] > self.config.max_joint_step_deg:
                self.stop(
                    f"joint {joint + 1} turned {turned[joint]:.1f} deg between two reads (more than max_joint_step_deg {self.config.max_joint_step_deg}): from {previous.angles[joint]:.1f} to {state.angles[joint]:.1f}"
                )
        self._check_tracking(state)

    def _check_tracking(self, state: ArmState) -> None:
        """A measured position more than tracking_error_mm from the target for longer than
        tracking_error_s stops the arm (blocked by something, or not following its commands)."""
        if self.target is None:
            return
        error = float(np.linalg.norm(state.coords[:3] - self.target[:3]))
        if error <= self.config.tracking_error_mm:
            self._lagging_since = None
            return
        now = time.monotonic()
        if self._lagging_since is None:
            self._lagging_since = now
        elif now - self._lagging_since > self.config.tracking_error_s:
            self.stop(
                f"tracking error: the measured position {np.round(state.coords[:3], 1).tolist()} has been more than {self.config.tracking_error_mm} mm from the target {np.round(self.target[:3], 1).tolist()} for {now - self._lagging_since:.1f} s (blocked?)"
            )

    # -- commanding ------------------------------------------------------------------------

    def command_delta(self, delta_unit: np.ndarray, gripper_unit: float) -> np.ndarray:
        """Move the target by `delta_unit` (six values in [-1, 1]: x, y, z, rx, ry, rz) scaled to
        step_mm / step_deg, within the box, the orientation limits and the lead limit of the
        measured pose; set the gripper from `gripper_unit` (-1 open, +1 closed). A non-finite value
        stops the arm before any command. Returns the target sent (mm, deg)."""
        assert self.target is not None
        values = np.append(np.asarray(delta_unit, dtype=float).reshape(-1), float(gripper_unit))
        self.check_action(values)
        delta = np.clip(values[:6], -1.0, 1.0) * np.repeat([self.config.step_mm, self.config.step_deg], 3)
        self._send_target(next_target(self.target, delta, self._measured_coords(), self.config), int(self.config.speed))
        grip = self.config.gripper
        fraction = (float(np.clip(values[6], -1.0, 1.0)) + 1.0) / 2.0
        self.gripper_command = grip.open + fraction * (grip.closed - grip.open)
        value = int(round(self.gripper_command))
        if self._sent_gripper is None or abs(value - self._sent_gripper) >= grip.deadband or value in (grip.open, grip.closed) and value != self._sent_gripper:
            self._call("set_gripper_value", value, int(grip.speed))
            self._sent_gripper = value
        return self.target

    def check_action(self, action: np.ndarray) -> None:
        """A NaN or infinite action value stops the arm (before anything is sent for it)."""
        values = np.asarray(action, dtype=float)
        if not np.all(np.isfinite(values)):
            self.stop(f"non-finite action {np.round(values, 3).tolist()}: nothing was sent for it")

    def home(self) -> ArmState:
        """Approach the home pose (gripper open) along a straight line inside the box, streaming
        targets `home_step_mm` / `home_step_deg` apart at the control rate, every read checked as
        in a step; stop if not there (within home_tolerance_mm, fingers open) in home_timeout_s."""
        config = self.config
        with self.stop_on_failure("homing failed"):
            state = self.read()
            self.check_pose(state)  # outside the box: stop, never drive from there
            self._call("set_gripper_value", int(config.gripper.open), int(config.gripper.speed))
            self._sent_gripper = config.gripper.open
            self.gripper_command = float(config.gripper.open)
            low, high = box_bounds(config)
            self.target = np.concatenate([np.clip(state.coords[:3], low, high), state.coords[3:]])
            self._lagging_since = None
            home = np.asarray(config.home, dtype=float)
            deadline = time.monotonic() + config.home_timeout_s
            self.rate.reset()
            while True:
                streamed = bool(np.all(np.abs(np.append(self.target[:3] - home[:3], wrap_deg(self.target[3:] - home[3:]))) < 0.05))
                at_home = np.linalg.norm(state.coords[:3] - home[:3]) <= config.home_tolerance_mm
                if streamed and at_home and abs(state.gripper - config.gripper.open) <= HOME_GRIPPER_TOLERANCE:
                    break
                if time.monotonic() > deadline:
                    self.stop(
                        f"the arm did not reach the home pose {list(config.home)} with the gripper open within home_timeout_s {config.home_timeout_s} s (at {np.round(state.coords, 1).tolist()}, gripper {state.gripper:.0f})"
                    )
                delta = approach_delta(self.target, home, config.home_step_mm, config.home_step_deg)
                self._send_target(next_target(self.target, delta, state.coords, config), int(config.home_speed))
                self.rate.wait()
                state = self.read()
                self.check_pose(state)
        self.rate.reset()
        return state

    def stop(self, reason: str) -> None:
        """Software stop (the arm holds its pose), latch it, then raise ArmStopped(reason)."""
        self.stop_reasons.append(reason)
        self._send_stop()
        stop_latch.latch(self.config.port, reason)
        raise ArmStopped(reason)

    def close(self) -> None:
        """Stop the arm (unless read-only), close the port and free its lock."""
        if self._open:
            self._open = False
            atexit.unregister(self._stop_at_exit)
            try:
                if self.robot is not None and not self.read_only:
                    self._send_stop()
                if self.robot is not None:
                    try:
                        self.robot.close()
                    except Exception:
                        pass
            finally:
                self._lock.release()
                exit_guard.release()

    # -- internals -------------------------------------------------------------------------

    @contextmanager
    def stop_on_failure(self, what: str) -> Iterator[None]:
        """Around work the arm depends on: Ctrl-C (or a guarded signal) stops the arm and stays a
        KeyboardInterrupt; any other exception stops it and is re-raised as ArmStopped("<what>: <error>")."""
        try:
            yield
        except KeyboardInterrupt as exc:
            self.stop_reasons.append(str(exc) or "Ctrl-C")
            self._send_stop()
            raise
        except ArmStopped:
            raise
        except Exception as exc:
            self.stop(f"{what}: {type(exc).__name__}: {exc}")

    def _measured_coords(self) -> np.ndarray:
        return self.measured.coords if self.measured is not None else np.asarray(self.target)

    def _send_target(self, target: np.ndarray, speed: int) -> None:
        self.target = target
        self._call("send_coords", [round(float(v), 1) for v in target], speed)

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
        if self._open and not self.read_only:
            self._send_stop()


def _is_six(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 6


def _is_level(value: Any) -> bool:
    return isinstance(value, int) and 0 <= value <= 255
