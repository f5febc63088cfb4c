"""Cartesian targets as ManiSkill `pd_ee_delta_pose` actions (Panda), and a closed-loop top-down grasp.

A normalised `pd_ee_delta_pose` action is `[dx, dy, dz, rx, ry, rz, g]` in [-1, 1]: the
position part is scaled by 0.1 m and the rotation part (XYZ Euler angles in the robot's root
frame, see `rotation_command` for its sign) by 0.1 rad. The target is the
*current* TCP pose plus the delta, so commanding the (clipped) error to a target servos the TCP
towards it. The Panda's root frame is the world frame shifted to the robot base (no rotation)
in every table-top task used here. `g` is +1 open (fingers at 0.04 m each), -1 closed.

The TCP frame (`panda_hand_tcp`) has z the approach axis (down for a top-down grasp) and y the
axis the fingers close along; "yaw" below is the angle of that closing axis in the world xy
plane.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

POS_SCALE = 0.1  # metres per unit action
ROT_SCALE = 0.1  # radians per unit action
OPEN = 1.0
CLOSE = -1.0
FINGERS_OPEN = 0.06  # finger opening (m, both fingers) above which the gripper counts as open (max 0.08)
FINGERS_SHUT = 0.005  # opening below which the fingers have closed on nothing


def to_numpy(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, dtype=np.float64)


def quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64).reshape(4)
    return Rotation.from_quat(q[[1, 2, 3, 0]]).as_matrix()


@dataclass(frozen=True)
class Pose:
    """A world-frame pose: position and 3x3 rotation (columns are the frame's axes)."""

    pos: np.ndarray
    rot: np.ndarray

    @property
    def closing_yaw(self) -> float:
        axis = self.rot[:, 1]
        return float(np.arctan2(axis[1], axis[0]))


def pose_of(entity: Any) -> Pose:
    """The pose of a ManiSkill actor or link (batch of one)."""
    raw = to_numpy(entity.pose.raw_pose).reshape(-1, 7)[0]
    return Pose(pos=raw[:3].copy(), rot=quat_wxyz_to_matrix(raw[3:]))


def tcp_pose(ms: Any) -> Pose:
    return pose_of(ms.agent.tcp)


def finger_opening(ms: Any) -> float:
    """Distance between the Panda fingers (sum of the two finger joints)."""
    return float(to_numpy(ms.agent.robot.get_qpos()).reshape(-1)[-2:].sum())


def yaw_of(rot: np.ndarray, axis: int = 0) -> float:
    """Angle in the world xy plane of one axis of a rotation matrix."""
    v = rot[:, axis]
    return float(np.arctan2(v[1], v[0]))


def nearest_symmetric_yaw(target: float, current: float, period: float) -> float:
    """The yaw `target + k * period` closest to `current` (for grasps symmetric under `period`)."""
    return current + float((target - current + period / 2) % period - period / 2)


def top_down_rotation(yaw: float) -> np.ndarray:
    """TCP orientation pointing straight down with the closing (y) axis at `yaw`."""
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=1)


def rotation_command(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The rotation part of the action that turns `current` towards `target`.

    Measured on ManiSkill 3.0.1's Panda: a rotation action `r` turns the TCP by the *inverse*
    of Euler-XYZ(r) in the root frame (action +rx turns it about world -x), so the command is
    the Euler-XYZ angles of the inverse of the root-frame rotation taking `current` to `target`."""
    return Rotation.from_matrix(current @ target.T).as_euler("XYZ")


def servo(
    pose: Pose,
    target_pos: np.ndarray,
    target_rot: np.ndarray,
    gripper: float,
    max_speed: float = 1.0,
    pos_gain: float = 1.0,
    rot_gain: float = 1.0,
) -> np.ndarray:
    """The `pd_ee_delta_pose` action moving the TCP towards a target pose.

    `max_speed` caps the norm of the position command (action units, 1.0 = 10 cm per step),
    which keeps the direction of travel when the error is large."""
    pos_cmd = pos_gain * (np.asarray(target_pos, dtype=np.float64) - pose.pos) / POS_SCALE
    norm = float(np.linalg.norm(pos_cmd))
    if norm > max_speed:
        pos_cmd *= max_speed / norm
    rot_cmd = rot_gain * rotation_command(pose.rot, target_rot) / ROT_SCALE
    return np.clip(np.concatenate([pos_cmd, rot_cmd, [gripper]]), -1.0, 1.0).astype(np.float32)


@dataclass(frozen=True)
class GraspPoint:
    """Where and how to grasp top-down: TCP position, closing-axis yaw and the grasp's yaw symmetry."""

    pos: np.ndarray
    yaw: float
    yaw_period: float = np.pi
    hover: float = 0.08  # height above `pos` of the pre-grasp pose
    xy_tolerance: float = 0.012  # misalignment at which the funnel lets the TCP reach `pos`
    yaw_tolerance: float = 0.2
    funnel_slope: float = 3.0  # extra height allowed per metre of xy misalignment


@dataclass
class GraspController:
    """Closed-loop top-down grasping of one grasp point, re-decided from the state every step.

    The TCP servos towards the grasp point's xy while the height it may descend to grows with
    the xy / yaw misalignment (a funnel), so perturbations slow the descent instead of
    restarting it. The only memory is a short close timer that keeps the fingers closing for
    a few steps before a missed grasp is declared (no open/close chattering)."""

    close_steps: int = 6
    speed: float = 0.6
    _closing_for: int = 0

    def reset(self) -> None:
        self._closing_for = 0

    def act(self, pose: Pose, opening: float, point: GraspPoint) -> np.ndarray:
        yaw = nearest_symmetric_yaw(point.yaw, pose.closing_yaw, point.yaw_period)
        rot = top_down_rotation(yaw)
        xy_err = float(np.linalg.norm(pose.pos[:2] - point.pos[:2]))
        yaw_err = abs(yaw - pose.closing_yaw)
        height = pose.pos[2] - point.pos[2]

        if self._closing_for > 0:
            self._closing_for -= 1
            if opening > FINGERS_SHUT or self._closing_for > self.close_steps // 2:
                return servo(pose, point.pos, rot, CLOSE, max_speed=0.2)
            self._closing_for = 0  # closed on nothing: re-open and re-try below

        aligned = xy_err < point.xy_tolerance and yaw_err < point.yaw_tolerance
        if aligned and height < 0.012 and opening > FINGERS_OPEN:
            self._closing_for = self.close_steps
            return servo(pose, point.pos, rot, CLOSE, max_speed=0.2)

        misalignment = max(xy_err - point.xy_tolerance, 0.0) * point.funnel_slope
        misalignment += max(yaw_err - point.yaw_tolerance, 0.0) * 0.1
        allowed = min(misalignment, point.hover)
        if opening < FINGERS_OPEN:
            allowed = max(allowed, 0.5 * point.hover)  # open the fingers before going down
        target = np.array([point.pos[0], point.pos[1], point.pos[2] + allowed])
        if xy_err > 0.03 and height < 0.6 * point.hover:
            target[:2] = pose.pos[:2]  # too low to travel sideways: rise first
        return servo(pose, target, rot, OPEN, max_speed=self.speed)


@dataclass
class IntegralServo:
    """`servo` plus integral action, for precise phases under load.

    The PD controller's target is the current pose plus the delta, so a held object's weight
    leaves a steady-state offset of a few millimetres (more than PegInsertionSide's 3 mm
    clearance). The integral shifts the target by the accumulated error (clipped: no windup)."""

    ki: float = 0.1
    pos_limit: float = 0.02  # m
    rot_limit: float = 0.1  # rad
    _pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    _rot: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def reset(self) -> None:
        self._pos = np.zeros(3)
        self._rot = np.zeros(3)

    def act(self, pose: Pose, target_pos: np.ndarray, target_rot: np.ndarray, gripper: float, max_speed: float = 1.0) -> np.ndarray:
        pos_err = np.asarray(target_pos, dtype=np.float64) - pose.pos
        rot_err = Rotation.from_matrix(target_rot @ pose.rot.T).as_rotvec()
        self._pos = np.clip(self._pos + self.ki * pos_err, -self.pos_limit, self.pos_limit)
        self._rot = np.clip(self._rot + self.ki * rot_err, -self.rot_limit, self.rot_limit)
        shifted_rot = Rotation.from_rotvec(self._rot).as_matrix() @ target_rot
        return servo(pose, target_pos + self._pos, shifted_rot, gripper, max_speed=max_speed)
