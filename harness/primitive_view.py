"""What a task offers primitive-based methods (MAPLE): where the end effector is in the flat
observation, how a low-level action moves it, the workspace box, and the affordance keypoints.

A task that offers it implements `Task.primitive_view(env) -> PrimitiveView` for one of its envs;
the method reaches it through `TrainContext.primitive_view(env)` (methods never import tasks).
Everything except `keypoints` is read from the flat observation, so a primitive can run inside
the harness's evaluator, which only passes observations. `keypoints()` reads privileged state of
the env the view was made for and is used only for the affordance reward during training.

Action layout (the low-level env's Box(-1, 1) actions): `pos_action` holds the translation
command, one unit moving the goal by `pos_scale` metres; `rot_action` (if any) the axis-angle
rotation command, one unit = `rot_scale` rad, in the same (world) frame; `gripper_action` (if
any) the gripper command, -1 open, +1 close.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PrimitiveView:
    eef_pos: slice  # the end-effector position in the flat observation (2 or 3 entries)
    pos_action: slice  # the translation command in the action (as many entries as eef_pos)
    pos_scale: float  # metres per unit of translation command
    workspace_low: np.ndarray  # [len(eef_pos)] the box primitive targets are mapped into
    workspace_high: np.ndarray
    keypoints: Callable[[], dict[str, np.ndarray]]  # primitive name -> [K, len(eef_pos)] points, now
    keypoint_box: np.ndarray  # half-widths of the box around a keypoint where the affordance is 1
    act_dim: int
    eef_quat: slice | None = None  # orientation (xyzw) of the frame `down_rotation` is given in
    down_rotation: np.ndarray | None = None  # 3x3: that frame pointing down with yaw 0 (world)
    rot_action: slice | None = None
    rot_scale: float = 0.5
    gripper_action: int | None = None

    @property
    def pos_dim(self) -> int:
        return len(self.workspace_low)

    @property
    def has_yaw(self) -> bool:
        return self.eef_quat is not None and self.rot_action is not None and self.down_rotation is not None

    @property
    def has_gripper(self) -> bool:
        return self.gripper_action is not None
