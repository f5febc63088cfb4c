"""The three real-robot tasks' rules on the measured myCobot state (no object sensing): the
task's observation part, its stage rule, its success detector where proprioception can give one,
and the calibrated waypoints the scripted expert follows (tasks/mycobot/README.md, "Tasks").

"Holding" is read from the gripper: commanded closed, yet the measured opening stays more than
`gripper.holding_above` from the closed value (the fingers stopped on an object).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.errors import UserError
from tasks.mycobot.arm import ArmState
from tasks.mycobot.config_types import ArmConfig

# A waypoint: target coords (mm, deg), gripper (-1 open, +1 closed), steps to stay there after arriving.
Waypoint = tuple[np.ndarray, float, int]
GRIP_SETTLE_STEPS = 5


def _point(settings: dict[str, Any], key: str, size: int, source: str) -> np.ndarray:
    try:
        value = np.asarray(settings[key], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise UserError(f"{source}: task setting {key!r} is missing or not numeric (expected {size} numbers)") from None
    if value.shape[-1:] != (size,):
        raise UserError(f"{source}: task setting {key!r} = {settings[key]!r}: expected {size} numbers per entry")
    return value


class _Logic:
    stage_names: tuple[str, ...] = ()
    has_detector = False
    task_obs_size = 0

    def __init__(self, config: ArmConfig, settings: dict[str, Any]) -> None:
        self.config, self.settings = config, settings
        self.hover = float(settings.get("hover_mm", 60.0))
        self.tool = np.asarray(config.home[3:], dtype=float)  # tool orientation: the home's (e.g. pointing down)

    def holding(self, state: ArmState, gripper_command: float) -> bool:
        grip = self.config.gripper
        commanded_closed = abs(gripper_command - grip.closed) < abs(gripper_command - grip.open)
        return commanded_closed and abs(state.gripper - grip.closed) > grip.holding_above

    def task_obs(self) -> np.ndarray:
        return np.zeros(0, dtype=np.float32)

    def pose(self, xyz: np.ndarray, rz_offset: float = 0.0) -> np.ndarray:
        rot = self.tool.copy()
        rot[2] = (rot[2] + rz_offset + 180.0) % 360.0 - 180.0
        return np.concatenate([np.asarray(xyz, dtype=float), rot])

    def pick(self, xyz: np.ndarray) -> list[Waypoint]:
        above = xyz + [0.0, 0.0, self.hover]
        return [(self.pose(above), -1.0, 0), (self.pose(xyz), -1.0, 0), (self.pose(xyz), 1.0, GRIP_SETTLE_STEPS)]

    def place(self, xyz: np.ndarray, rz: float = 0.0) -> list[Waypoint]:
        above = xyz + [0.0, 0.0, self.hover]
        return [(self.pose(above, rz), 1.0, 0), (self.pose(xyz, rz), 1.0, 0), (self.pose(xyz, rz), -1.0, GRIP_SETTLE_STEPS), (self.pose(above, rz), -1.0, 0)]


@dataclass
class _Grasp:
    xyz: np.ndarray
    rz: float
    steps_rotated: int = 0


class TargetGraspLogic(_Logic):
    """Grasp the episode's target item among the configured ones (its one-hot is observed), lift
    it, turn the wrist by `rotate_deg` and hold it there for `dwell_steps`. Detector: the grasp
    closed within `grasp_tolerance_mm` (xy) of the target's calibrated position, the fingers still
    stopped on it, lifted by `lift_mm` and turned, for `dwell_steps` consecutive steps."""

    stage_names = ("reach", "grasp", "rotate")
    has_detector = True

    def __init__(self, config: ArmConfig, settings: dict[str, Any]) -> None:
        super().__init__(config, settings)
        self.items = _point(settings, "items", 3, config.source)
        if self.items.ndim != 2 or len(self.items) < 3:
            raise UserError(f"{config.source}: target_grasp needs 'items' with at least 3 positions (the target and two or more distractors)")
        self.names = list(settings.get("item_names") or [f"item {i}" for i in range(len(self.items))])
        self.lift = float(settings.get("lift_mm", 50.0))
        self.rotate = float(settings.get("rotate_deg", 30.0))
        self.dwell = int(settings.get("dwell_steps", 10))
        self.tolerance = float(settings.get("grasp_tolerance_mm", 20.0))
        self.task_obs_size = len(self.items)
        self.target = 0
        self.grasp: _Grasp | None = None

    def reset(self, rng: np.random.Generator) -> str:
        self.target = int(rng.integers(len(self.items)))
        self.grasp = None
        return f"target_grasp: the target is {self.names[self.target]} at {self.items[self.target].tolist()} mm; place the others at their marks"

    def task_obs(self) -> np.ndarray:
        return np.eye(len(self.items), dtype=np.float32)[self.target]

    def update(self, state: ArmState, gripper_command: float) -> tuple[int, bool]:
        if not self.holding(state, gripper_command):
            self.grasp = None
            return 0, False
        if self.grasp is None:
            self.grasp = _Grasp(state.coords[:3].copy(), float(state.coords[5]))
        turned = abs((state.coords[5] - self.grasp.rz + 180.0) % 360.0 - 180.0) >= self.rotate - 1.0
        lifted = state.coords[2] >= self.grasp.xyz[2] + self.lift - 2.0
        if not (turned and lifted):
            self.grasp.steps_rotated = 0
            return 1, False
        self.grasp.steps_rotated += 1
        on_target = float(np.linalg.norm(self.grasp.xyz[:2] - self.items[self.target][:2])) <= self.tolerance
        return 2, on_target and self.grasp.steps_rotated >= self.dwell

    def waypoints(self) -> list[Waypoint]:
        item = self.items[self.target]
        lifted = item + [0.0, 0.0, self.lift]
        return [*self.pick(item), (self.pose(lifted), 1.0, 0), (self.pose(lifted, self.rotate), 1.0, self.dwell + 2)]


class HighShelfLogic(_Logic):
    """Pick the object from its mark and place it on the shelf at `shelf` = [x, y, z, rz] within
    `pose_tolerance_mm` / `pose_tolerance_deg`. The placement cannot be sensed: the stage rule sees
    the release pose, success is the operator's key."""

    stage_names = ("reach", "grasp", "transport", "place")

    def __init__(self, config: ArmConfig, settings: dict[str, Any]) -> None:
        super().__init__(config, settings)
        self.object = _point(settings, "object", 3, config.source)
        self.shelf = _point(settings, "shelf", 4, config.source)
        self.tol_mm = float(settings.get("pose_tolerance_mm", 10.0))
        self.tol_deg = float(settings.get("pose_tolerance_deg", 10.0))
        self.was_holding = False
        self.placed = False

    def reset(self, rng: np.random.Generator) -> str:
        self.was_holding = self.placed = False
        return f"high_shelf: put the object at {self.object.tolist()} mm; shelf release pose {self.shelf.tolist()}"

    def _at_shelf(self, state: ArmState) -> bool:
        rz_error = abs((state.coords[5] - self.pose(self.shelf[:3], self.shelf[3])[5] + 180.0) % 360.0 - 180.0)
        return float(np.linalg.norm(state.coords[:3] - self.shelf[:3])) <= self.tol_mm and rz_error <= self.tol_deg

    def update(self, state: ArmState, gripper_command: float) -> tuple[int, bool]:
        holding = self.holding(state, gripper_command)
        if self.was_holding and not holding:
            self.placed = self._at_shelf(state)
        self.was_holding = holding
        if holding:
            self.placed = False
            return (2 if state.coords[2] >= self.shelf[2] - self.tol_mm else 1), False
        return (3 if self.placed else 0), False

    def waypoints(self) -> list[Waypoint]:
        return [*self.pick(self.object), *self.place(self.shelf[:3], self.shelf[3])]


class StackingLogic(_Logic):
    """`blocks` lists 2 or 3 block grasp points (mm); the first block is the base and stays, the
    others are picked in order and stacked on it, each `block_height_mm` above the previous. The
    stage rule counts releases at the right height over the base; success is the operator's key."""

    stage_names = ("reach", "grasp", "transport", "stacked")

    def __init__(self, config: ArmConfig, settings: dict[str, Any]) -> None:
        super().__init__(config, settings)
        self.blocks = _point(settings, "blocks", 3, config.source)
        if self.blocks.ndim != 2 or not 2 <= len(self.blocks) <= 3:
            raise UserError(f"{config.source}: stacking needs 'blocks' with 2 or 3 positions")
        self.stack = self.blocks[0]
        self.height = float(settings.get("block_height_mm", 25.0))
        self.tol_mm = float(settings.get("pose_tolerance_mm", 10.0))
        self.was_holding = False
        self.stacked = 0

    def reset(self, rng: np.random.Generator) -> str:
        self.was_holding, self.stacked = False, 0
        return f"stacking: put the {len(self.blocks)} blocks at {self.blocks.tolist()} mm (the first is the base)"

    def _level(self, k: int) -> np.ndarray:
        return self.stack + [0.0, 0.0, self.height * k]

    def update(self, state: ArmState, gripper_command: float) -> tuple[int, bool]:
        holding = self.holding(state, gripper_command)
        if self.was_holding and not holding and self.stacked < len(self.blocks) - 1:
            if float(np.linalg.norm(state.coords[:3] - self._level(self.stacked + 1))) <= self.tol_mm:
                self.stacked += 1
        self.was_holding = holding
        if self.stacked == len(self.blocks) - 1:
            return 3, False
        if holding:
            return (2 if state.coords[2] >= self._level(self.stacked + 1)[2] else 1), False
        return 0, False

    def waypoints(self) -> list[Waypoint]:
        points: list[Waypoint] = []
        for k, block in enumerate(self.blocks[1:], start=1):
            points += [*self.pick(block), *self.place(self._level(k))]
        return points
