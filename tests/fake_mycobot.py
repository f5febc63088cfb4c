"""A fake myCobot 280 firmware on a pseudo-terminal, so pymycobot's own serial code is exercised.

`FakeMyCobot()` opens a pty pair (`os.openpty`); `.port` is the slave device path that
`pymycobot.MyCobot280(port)` opens exactly like /dev/ttyUSB0. A thread reads frames from the
master side: FE FE LEN CMD payload FA (LEN = len(payload) + 2). Every command is answered with a
frame of the same CMD, as pymycobot's `_res` waits for one (it retries three times, 0.5 s each,
and returns -1 without it):

- queries answer their value: GET_ANGLES / GET_COORDS 12 bytes (six big-endian int16:
  angles x100; coords x, y, z x10 and rx, ry, rz x100); single-value queries one byte;
- every other command answers one status byte (1).

The arm state is simple kinematics, no dynamics: the end effector moves towards the last
`send_coords` target at `speed_mm_s` (x `speed` / 100), its rotation at `speed_deg_s`; joint
angles follow a fixed linear map of the coords (enough for observations); the gripper value
moves towards its target, stopping at `object_width` while closing when an object is set between
the fingers. `commands` records every command id received (and `frames` the raw frames), so tests
can assert that STOP was sent and RELEASE_ALL_SERVOS never was. `drop_link()` makes the firmware go
silent (it still records), as a pulled cable or a hung controller does; `block()` holds the end
effector where it is whatever the target (an obstacle in the way); `close()` closes the pty for good.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty

import numpy as np

HEADER, FOOTER = 0xFE, 0xFA
GET_ERROR_INFO = 0x07
IS_POWER_ON = 0x12
RELEASE_ALL_SERVOS = 0x13
IS_CONTROLLER_CONNECTED = 0x14
SET_FRESH_MODE = 0x16
GET_FRESH_MODE = 0x17
GET_ANGLES = 0x20
SEND_ANGLES = 0x22
GET_COORDS = 0x23
SEND_COORDS = 0x25
PAUSE = 0x26
STOP = 0x29
IS_MOVING = 0x2B
GET_GRIPPER_VALUE = 0x65
SET_GRIPPER_STATE = 0x66
SET_GRIPPER_VALUE = 0x67

HOME_COORDS = (150.0, -60.0, 250.0, -180.0, 0.0, -45.0)


def _int16s(values: list[float]) -> bytes:
    return b"".join(int(round(v)).to_bytes(2, "big", signed=True) for v in values)


class FakeMyCobot:
    """The fake firmware (see module docstring). Use as a context manager or call close()."""

    def __init__(self, start_coords: tuple[float, ...] = HOME_COORDS, speed_mm_s: float = 5000.0, speed_deg_s: float = 1800.0, fresh_mode: int = 1) -> None:
        self.master, self._slave = os.openpty()
        tty.setraw(self.master)
        self.port = os.ttyname(self._slave)
        self.coords = np.array(start_coords, dtype=float)
        self.target = self.coords.copy()
        self.speed_mm_s, self.speed_deg_s = speed_mm_s, speed_deg_s
        self.move_speed = 100
        self.gripper = 100.0
        self.gripper_target = 100.0
        self.object_width: float | None = None  # gripper value at which the fingers meet an object
        self.fresh_mode = fresh_mode
        self.commands: list[int] = []
        self.frames: list[bytes] = []
        self.sent_coords: list[list[float]] = []
        self.send_times: list[float] = []
        self._silent = False
        self._blocked = False
        self._closed = False
        self._lock = threading.Lock()
        self._last = time.monotonic()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    # -- what tests drive ------------------------------------------------------------------

    def drop_link(self) -> None:
        """The controller goes silent: commands are still received (and recorded), never answered."""
        self._silent = True

    def block(self) -> None:
        """Something holds the end effector: it stays where it is, whatever the target."""
        self._blocked = True

    def set_coords(self, coords: list[float]) -> None:
        """Teleport the end effector (as if knocked or mis-calibrated); the target follows."""
        with self._lock:
            self.coords = np.array(coords, dtype=float)
            self.target = self.coords.copy()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._thread.join(timeout=2)

    def __enter__(self) -> FakeMyCobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the firmware --------------------------------------------------------------------------

    def _advance(self) -> None:
        now = time.monotonic()
        dt, self._last = now - self._last, now
        if self._blocked:
            return
        scale = max(self.move_speed, 1) / 100.0
        delta = self.target[:3] - self.coords[:3]
        dist = float(np.linalg.norm(delta))
        step = self.speed_mm_s * scale * dt
        self.coords[:3] = self.target[:3] if dist <= step else self.coords[:3] + delta * (step / dist)
        rot = (self.target[3:] - self.coords[3:] + 180.0) % 360.0 - 180.0
        self.coords[3:] += np.clip(rot, -self.speed_deg_s * scale * dt, self.speed_deg_s * scale * dt)
        self.coords[3:] = (self.coords[3:] + 180.0) % 360.0 - 180.0
        goal = self.gripper_target
        if self.object_width is not None and goal < self.object_width:
            goal = self.object_width
        self.gripper += float(np.clip(goal - self.gripper, -300.0 * dt, 300.0 * dt))

    def angles(self) -> list[float]:
        x, y, z, rx, ry, rz = self.coords
        tilt = (rx + 360.0) % 360.0 - 180.0  # rx relative to the tool-down pose (+-180), continuous through it
        return [float(np.degrees(np.arctan2(y, x))), (z - 250.0) / 5.0, (x - 150.0) / 5.0, ry / 2.0, tilt / 4.0 + 45.0, rz]

    def _serve(self) -> None:
        buffer = b""
        while not self._closed:
            try:
                ready, _, _ = select.select([self.master], [], [], 0.05)
                if not ready:
                    with self._lock:
                        self._advance()
                    continue
                chunk = os.read(self.master, 1024)
            except OSError:
                return
            if not chunk:
                return
            buffer += chunk
            while True:
                start = buffer.find(bytes([HEADER, HEADER]))
                if start < 0 or len(buffer) < start + 3:
                    break
                end = start + 2 + buffer[start + 2] + 1
                if len(buffer) < end:
                    break
                frame, buffer = buffer[start:end], buffer[end:]
                if frame[-1] != FOOTER:
                    continue
                reply = self._handle(frame)
                if reply is not None and not self._silent:
                    try:
                        os.write(self.master, reply)
                    except OSError:
                        return

    def _handle(self, frame: bytes) -> bytes | None:
        cmd, payload = frame[3], frame[4:-1]
        with self._lock:
            self._advance()
            self.commands.append(cmd)
            self.frames.append(frame)
            if self._silent:
                return None
            data = self._answer(cmd, payload)
        return bytes([HEADER, HEADER, len(data) + 2, cmd]) + data + bytes([FOOTER])

    def _answer(self, cmd: int, payload: bytes) -> bytes:
        if cmd == GET_ANGLES:
            return _int16s([a * 100 for a in self.angles()])
        if cmd == GET_COORDS:
            return _int16s([*(self.coords[:3] * 10), *(self.coords[3:] * 100)])
        if cmd == GET_GRIPPER_VALUE:
            return bytes([int(round(self.gripper))])
        if cmd in (IS_POWER_ON, IS_CONTROLLER_CONNECTED):
            return bytes([1])
        if cmd == GET_FRESH_MODE:
            return bytes([self.fresh_mode])
        if cmd == GET_ERROR_INFO:
            return bytes([0])
        if cmd == IS_MOVING:
            return bytes([int(np.linalg.norm(self.target[:3] - self.coords[:3]) > 0.5)])
        if cmd == SET_FRESH_MODE:
            self.fresh_mode = payload[0]
        elif cmd == SEND_COORDS:
            values = [int.from_bytes(payload[i : i + 2], "big", signed=True) for i in range(0, 12, 2)]
            self.target = np.array([v / 10.0 for v in values[:3]] + [v / 100.0 for v in values[3:]])
            self.move_speed = payload[12]
            self.sent_coords.append(self.target.tolist())
            self.send_times.append(time.monotonic())
        elif cmd == SET_GRIPPER_VALUE:
            self.gripper_target = float(payload[0])
        elif cmd == SET_GRIPPER_STATE:
            self.gripper_target = 100.0 if payload[0] == 0 else 0.0
        elif cmd in (STOP, PAUSE):
            self.target = self.coords.copy()
        return bytes([1])
