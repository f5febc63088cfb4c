"""`MyCobotEnv`: a real myCobot 280 task as a `gymnasium.Env` (the contract of harness/task_api.py).

- Action: Box(-1, 1, (7,)): end-effector deltas [dx, dy, dz] x `step_mm` and [drx, dry, drz] x
  `step_deg` (the vendor's coords frame: base frame, mm and degrees), and the gripper (-1 open,
  +1 closed), tracked by the vendor controller's `send_coords` in fresh mode. The loop holds
  `control_hz`: `step` returns one control period after the previous one.
- Observation (flat float32, keys in this order, which is alphabetical):
  `ee_pos` 3 (m), `ee_rot` 6 (sin and cos of rx, ry, rz: continuous through +-180 deg, where the
  tool-down pose sits), `gripper` 1 (opening 0..1), `joint_angles` 6 (rad), `task` (task-specific:
  e.g. the target's one-hot), then `image` (3, H, W) in [0, 1] for the rgb variants.
- `info["success"]`: the task's detector where one exists (target_grasp), else the operator's key
  press (`s` on the terminal running the episode), sticky for the episode; `info["stage"]` from the
  task's stage rule on the measured state; `info["operator"]` says which.
- Reward: 1 on success steps, else stage / number of stages.
- `reset(seed)`: drives home slowly; the seed draws the episode's task variation (e.g. which item
  is the target), which is printed for the operator to arrange.
- `get_state()`: measured angles (6), coords (6), gripper value (1), commanded target (6) and
  gripper command (1), raw units.
"""

from __future__ import annotations

import os
import select
import sys
from typing import Any, Protocol, TextIO

import gymnasium as gym
import numpy as np

from tasks.mycobot.arm import ArmState, SafeArm
from tasks.mycobot.config_types import ArmConfig

ACTION_DIM = 7


class RealTaskLogic(Protocol):
    """What a real task adds to the arm: its observation part, stage rule and (optional) detector."""

    stage_names: tuple[str, ...]
    task_obs_size: int
    has_detector: bool

    def reset(self, rng: np.random.Generator) -> str: ...  # returns the line told to the operator

    def task_obs(self) -> np.ndarray: ...

    def update(self, state: ArmState, gripper_command: float) -> tuple[int, bool]: ...  # stage, detected success


class OperatorSignal:
    """The operator marks success by typing `s` (and Enter, or a key in cbreak mode) on `stream`.
    Non-blocking; nothing happens when the stream is not readable (no terminal: CI)."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stdin

    def pressed(self) -> bool:
        try:
            fd = self.stream.fileno()
            ready, _, _ = select.select([fd], [], [], 0)
        except (OSError, ValueError):
            return False
        if not ready:
            return False
        text = os.read(fd, 1024).decode(errors="ignore")
        return "s" in text.lower()


class MyCobotEnv(gym.Env):
    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, config: ArmConfig, horizon: int, logic: RealTaskLogic, image_shape: tuple[int, int, int] | None = None, operator: OperatorSignal | None = None, announce: Any = print) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        self.config, self.horizon, self.logic = config, int(horizon), logic
        self.obs_keys: tuple[str, ...] = ("ee_pos", "ee_rot", "gripper", "joint_angles", "task") + (("image",) if image_shape else ())
        self.obs_key_sizes: tuple[int, ...] = (3, 6, 1, 6, logic.task_obs_size) + ((int(np.prod(image_shape)),) if image_shape else ())
        self.image_shape = image_shape
        self.image_offset = sum(self.obs_key_sizes[:-1]) if image_shape else None
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(sum(self.obs_key_sizes),), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self.operator = operator or OperatorSignal()
        self._announce = announce
        self.camera = None
        self.arm = SafeArm(config)
        try:
            if image_shape is not None:
                if config.camera is None:
                    from harness.errors import UserError

                    raise UserError(f"{config.source}: the rgb variant needs 'camera: {{device: 0}}' (the wrist camera)")
                from tasks.mycobot.camera import WristCamera

                self.camera = WristCamera(config.camera, image_shape)
        except BaseException:
            self.arm.close()
            raise
        self._state: ArmState | None = None
        self._t = 0
        self._success = False
        self.episode_operator_marks: list[int] = []

    # -- gymnasium API -----------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        line = self.logic.reset(self.np_random)
        if line:
            self._announce(line)
        self._state = self.arm.home()
        self.arm.check_pose(self._state)
        self._t, self._success = 0, False
        self.episode_operator_marks = []
        stage, _ = self.logic.update(self._state, self.arm.gripper_command)
        return self._observe(), {"success": False, "stage": stage, "operator": not self.logic.has_detector}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        raw = np.asarray(action, dtype=np.float64).reshape(ACTION_DIM)
        self.arm.check_action(raw)  # before clipping, which would turn an infinity into 1
        command = np.clip(raw, -1.0, 1.0)
        with self.arm.stop_on_failure("control step failed"):
            self.arm.command_delta(command[:6], float(command[6]))
            self.arm.rate.wait()
            self._state = self.arm.read()
            self.arm.check_pose(self._state)
        self._t += 1
        stage, detected = self.logic.update(self._state, self.arm.gripper_command)
        if self.logic.has_detector:
            self._success = detected
        elif self.operator.pressed():
            self._success = True
            self.episode_operator_marks.append(self._t)
        reward = 1.0 if self._success else stage / len(self.logic.stage_names)
        info = {"success": bool(self._success), "stage": int(stage), "operator": not self.logic.has_detector}
        return self._observe(), float(reward), False, self._t >= self.horizon, info

    def close(self) -> None:
        if self.camera is not None:
            self.camera.close()
        self.arm.close()

    # -- what the harness and the experts read -----------------------------------------------------

    @property
    def state(self) -> ArmState:
        assert self._state is not None, "reset() first"
        return self._state

    def get_state(self) -> np.ndarray:
        s = self.state
        target = self.arm.target if self.arm.target is not None else s.coords
        return np.concatenate([s.angles, s.coords, [s.gripper], target, [self.arm.gripper_command]]).astype(np.float64)

    def _observe(self) -> np.ndarray:
        """The observation; a camera that fails (unplugged, no frame) stops the arm first."""
        with self.arm.stop_on_failure("wrist camera failed"):
            return self._obs()

    def _obs(self) -> np.ndarray:
        s = self.state
        rot = np.radians(s.coords[3:])
        parts = [s.coords[:3] / 1000.0, np.sin(rot), np.cos(rot), [s.gripper / 100.0], np.radians(s.angles), self.logic.task_obs()]
        if self.camera is not None:
            parts.append(self.camera.frame().reshape(-1))
        return np.concatenate(parts).astype(np.float32)
