"""PegInsertionSide expert: grasp the peg behind its centre, carry it to a pre-insertion pose in
front of the hole, align its axis with the hole's (3 mm clearance), then push it in.

The alignment and insertion are servoed on the *peg's* pose, measured every step, and mapped to
a TCP target through the current in-hand transform (TCP relative to peg), so slip in the grasp
and perturbations are corrected rather than replayed. ManiSkill's own motion-planning solution
(mani_skill.examples.motionplanning, mplib, joint-position control) follows the same waypoints
open-loop; this one runs on the benchmark's `pd_ee_delta_pose` controller.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from tasks.maniskill.experts.motion import (
    CLOSE,
    FINGERS_OPEN,
    GraspController,
    GraspPoint,
    IntegralServo,
    Pose,
    finger_opening,
    pose_of,
    servo,
    tcp_pose,
    to_numpy,
    yaw_of,
)

STANDOFF = 0.012  # pre-insertion: the peg head this far in front of the hole's entrance
ALIGNED = 0.0015  # yz error (m) of head and centre at which the push starts (clearance is 3 mm)
KEEP_PUSHING = 0.0025  # once at the entrance, keep pushing while the yz errors stay below this
LIFT = 0.04  # lift the grasped peg this far off the table before travelling


def _matrix(pose: Pose) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = pose.rot, pose.pos
    return m


def _pose(m: np.ndarray) -> Pose:
    return Pose(pos=m[:3, 3].copy(), rot=m[:3, :3].copy())


def _raw_pose(pose_struct) -> Pose:
    raw = to_numpy(pose_struct.raw_pose).reshape(-1, 7)[0]
    return Pose(pos=raw[:3].copy(), rot=Rotation.from_quat(raw[[4, 5, 6, 3]]).as_matrix())


def _nearest_roll(rot_in_hole: np.ndarray) -> np.ndarray:
    """The hole-frame orientation for the peg: its axis along the hole's x, with the peg's
    current roll about that axis snapped to the nearest quarter turn (square cross-section)."""
    roll = np.arctan2(rot_in_hole[2, 1], rot_in_hole[1, 1])
    snapped = np.round(roll / (np.pi / 2)) * (np.pi / 2)
    return Rotation.from_euler("x", snapped).as_matrix()


@dataclass
class PegInsertionExpert:
    grasp: GraspController = field(default_factory=GraspController)
    precise: IntegralServo = field(default_factory=IntegralServo)
    _pushing: bool = False

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.precise.reset()
        self._pushing = False

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        ms = env.unwrapped.ms
        peg = pose_of(ms.peg)
        half_length = float(to_numpy(ms.peg_half_sizes).reshape(-1, 3)[0, 0])
        radius = float(to_numpy(ms.peg_half_sizes).reshape(-1, 3)[0, 2])
        pose = tcp_pose(ms)
        opening = finger_opening(ms)
        grasped = bool(to_numpy(ms.agent.is_grasping(ms.peg)).reshape(-1)[0])

        if not (grasped and opening < FINGERS_OPEN):
            self._pushing = False
            self.precise.reset()
            back = max(0.05, half_length / 2 + 0.01)  # grasp behind the centre, as ManiSkill's solution does
            point = GraspPoint(pos=peg.pos - back * peg.rot[:, 0] - [0.0, 0.0, 0.005], yaw=yaw_of(peg.rot, 0) + np.pi / 2, yaw_period=np.pi)
            return self.grasp.act(pose, opening, point)

        hole = _raw_pose(ms.box_hole_pose)
        hole_m, peg_m, tcp_m = _matrix(hole), _matrix(peg), _matrix(pose)
        peg_in_hole = np.linalg.inv(hole_m) @ peg_m
        head = peg_in_hole[:3, :3] @ np.array([half_length, 0.0, 0.0]) + peg_in_hole[:3, 3]
        centre = peg_in_hole[:3, 3]
        yz_err = max(float(np.linalg.norm(head[1:])), float(np.linalg.norm(centre[1:])))
        entrance = -half_length  # the hole runs through the box: x in [-L, L] of the hole frame

        if peg.pos[2] < radius + LIFT and head[0] < entrance - 0.05:
            target_m = peg_m.copy()
            target_m[2, 3] = radius + LIFT + 0.01  # off the table first
            speed, far = 0.5, 1.0
        else:
            at_entrance = head[0] > entrance - STANDOFF - 0.004
            inside = head[0] > entrance + 0.005  # the hole guides the peg from here on: never back out
            if self._pushing and yz_err > KEEP_PUSHING and not inside:
                self._pushing = False
            if at_entrance and yz_err < ALIGNED:
                self._pushing = True
            # pushing: a carrot 1 cm ahead of the head along the hole axis; otherwise the standoff
            head_x = min(head[0] + 0.01, 0.01) if self._pushing else entrance - STANDOFF  # misaligned inside: back out
            target_in_hole = np.eye(4)
            target_in_hole[:3, :3] = _nearest_roll(peg_in_hole[:3, :3])
            target_in_hole[:3, 3] = target_in_hole[:3, :3] @ np.array([-half_length, 0.0, 0.0]) + [head_x, 0.0, 0.0]
            target_m = hole_m @ target_in_hole
            far = float(np.linalg.norm(target_m[:3, 3] - peg_m[:3, 3]))
            speed = 0.5 if far > 0.05 else 0.1
        tcp_target = _pose(target_m @ np.linalg.inv(peg_m) @ tcp_m)  # keep the in-hand transform
        if far > 0.03 and not self._pushing:
            self.precise.reset()
            return servo(pose, tcp_target.pos, tcp_target.rot, CLOSE, max_speed=speed)
        return self.precise.act(pose, tcp_target.pos, tcp_target.rot, CLOSE, max_speed=speed)
