"""Turning Cartesian targets into robosuite OSC_POSE delta actions (Panda, gripper pointing down).

An OSC_POSE action is `[dx, dy, dz, ax, ay, az, g]` in [-1, 1]: the position part is scaled
by 0.05 m and the axis-angle part by 0.5 rad (robosuite's BASIC controller `output_max`),
both in the robot base frame, which for the table-top Panda is the world frame rotated by
the identity. robosuite's controller sets its goal to *current pose + delta*, so commanding
the (clipped) error to a target makes the arm servo towards it. `g` is -1 open, +1 close.

The grip site's x axis is the axis the fingers close along; "yaw" below is the angle of that
axis in the world xy plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

POS_SCALE = 0.05  # metres per unit action (controller output_max)
ROT_SCALE = 0.5  # radians per unit action
OPEN = -1.0
CLOSE = 1.0


@dataclass(frozen=True)
class EefPose:
    """The grip site's pose in the world frame."""

    pos: np.ndarray
    rot: np.ndarray  # 3x3, columns are the site axes in world coordinates

    @property
    def finger_yaw(self) -> float:
        axis = self.rot[:, 0]
        return float(np.arctan2(axis[1], axis[0]))


def eef_pose(sim_env) -> EefPose:
    """Read the grip site pose of robot 0 from a robosuite environment."""
    site = sim_env.robots[0].eef_site_id["right"]
    data = sim_env.sim.data
    return EefPose(pos=np.array(data.site_xpos[site]), rot=np.array(data.site_xmat[site]).reshape(3, 3))


def nearest_symmetric_yaw(target: float, current: float, period: float) -> float:
    """The yaw `target + k * period` closest to `current` (for grasps symmetric under `period`)."""
    return current + float((target - current + period / 2) % period - period / 2)


def yaw_from_quat_xyzw(quat: np.ndarray) -> float:
    """Rotation about the world z axis of an object's orientation (xyzw quaternion)."""
    x_axis = Rotation.from_quat(quat).as_matrix()[:, 0]
    return float(np.arctan2(x_axis[1], x_axis[0]))


def top_down_rotation(yaw: float) -> np.ndarray:
    """Grip-site orientation pointing straight down with the finger axis at `yaw`."""
    x = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def servo(
    pose: EefPose,
    target_pos: np.ndarray,
    target_rot: np.ndarray,
    gripper: float,
    max_speed: float = 1.0,
    pos_gain: float = 1.0,
) -> np.ndarray:
    """The OSC_POSE action that moves the grip site towards a target pose.

    `max_speed` caps the norm of the position command (in action units, 1.0 = 5 cm goal
    offset) so the direction of travel is kept when the error is large.
    """
    pos_cmd = pos_gain * (np.asarray(target_pos) - pose.pos) / POS_SCALE
    norm = float(np.linalg.norm(pos_cmd))
    if norm > max_speed:
        pos_cmd *= max_speed / norm
    rot_err = Rotation.from_matrix(target_rot @ pose.rot.T).as_rotvec()
    rot_cmd = rot_err / ROT_SCALE
    action = np.concatenate([pos_cmd, rot_cmd, [gripper]])
    return np.clip(action, -1.0, 1.0).astype(np.float32)


def rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) of the rotation taking orientation `b` to orientation `a`."""
    return float(np.linalg.norm(Rotation.from_matrix(a @ b.T).as_rotvec()))


def nearest_finger_flip(rot: np.ndarray, current: np.ndarray) -> np.ndarray:
    """`rot` or `rot` turned 180 deg about its approach axis (the same grasp for a parallel
    gripper), whichever is closer to `current`."""
    flipped = rot * np.array([-1.0, -1.0, 1.0])
    return flipped if rotation_angle(flipped, current) < rotation_angle(rot, current) else rot
