"""A closed-loop grasp: a funnel along the approach axis onto a grasp pose, then close, or re-try.

`GraspController.act` is re-decided from the current state every step, so it recovers from
perturbations wherever they leave the arm (knocked object, failed grasp, gripper opened by
noise). The arm servos onto the grasp point's approach line while the stand-off it may close
down to grows with the lateral / orientation misalignment (a funnel), so jitter slows the
approach instead of restarting it. The only memory is a short close timer that keeps the
fingers closing for a few steps before a missed grasp is declared (no chattering).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tasks.robosuite.experts.motion import CLOSE, OPEN, EefPose, servo

FINGERS_OPEN = 0.06  # finger opening (m) above which the gripper counts as open
FINGERS_SHUT = 0.012  # opening below which the fingers have closed on nothing


@dataclass(frozen=True)
class GraspPoint:
    """A grasp pose: grip-site position and orientation; the approach axis is `rot[:, 2]`."""

    pos: np.ndarray
    rot: np.ndarray
    hover: float = 0.10  # stand-off of the pre-grasp pose along the approach axis
    lateral_tolerance: float = 0.012  # misalignment at which the funnel lets the gripper reach `pos`
    angle_tolerance: float = 0.15
    funnel_slope: float = 2.5  # extra stand-off allowed per metre of lateral misalignment

    @property
    def approach(self) -> np.ndarray:
        return self.rot[:, 2]


def finger_opening(gripper_qpos: np.ndarray) -> float:
    """Distance between the Panda fingers from robosuite's `robot0_gripper_qpos`."""
    return float(gripper_qpos[0] - gripper_qpos[1])


@dataclass
class GraspController:
    """Closed-loop grasping of one grasp point."""

    close_steps: int = 10
    speed: float = 1.0
    _closing_for: int = 0

    def reset(self) -> None:
        self._closing_for = 0

    def act(self, pose: EefPose, opening: float, point: GraspPoint) -> np.ndarray:
        """Action towards grasping `point` (the caller switches to its own logic once grasped)."""
        offset = pose.pos - point.pos
        standoff = -float(offset @ point.approach)  # > 0 when short of the grasp point
        lateral = float(np.linalg.norm(offset + standoff * point.approach))
        angle = float(np.linalg.norm(Rotation.from_matrix(point.rot @ pose.rot.T).as_rotvec()))

        if self._closing_for > 0:
            self._closing_for -= 1
            if opening > FINGERS_SHUT or self._closing_for > self.close_steps // 2:
                return servo(pose, point.pos, point.rot, CLOSE, max_speed=0.3, pos_gain=1.5)
            self._closing_for = 0  # closed on nothing: re-open and re-try below

        aligned = lateral < point.lateral_tolerance and angle < point.angle_tolerance
        if aligned and standoff < 0.015 and opening > FINGERS_OPEN * 0.9:
            self._closing_for = self.close_steps
            return servo(pose, point.pos, point.rot, CLOSE, max_speed=0.3, pos_gain=1.5)

        misalignment = max(lateral - point.lateral_tolerance, 0.0) * point.funnel_slope
        misalignment += max(angle - point.angle_tolerance, 0.0) * 0.3
        allowed = min(misalignment, point.hover)
        if opening < FINGERS_OPEN:
            allowed = max(allowed, 0.5 * point.hover)  # open the fingers before closing in
        target = point.pos - allowed * point.approach
        if lateral > 0.04 and standoff < 0.6 * point.hover:
            # Too close to travel sideways: back off along the approach axis first.
            target = pose.pos - (0.6 * point.hover - standoff) * point.approach
        return servo(pose, target, point.rot, OPEN, max_speed=self.speed, pos_gain=2.5)
