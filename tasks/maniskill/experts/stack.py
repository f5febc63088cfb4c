"""StackCube expert: grasp cube A top-down, lift it clear of cube B, align it over B, lower it onto
B, let go and rise (ManiSkill's success: A on B within tolerance, A static, A not grasped).

Closed-loop: each step picks its phase from privileged state (cube poses, TCP pose, finger
opening, ManiSkill's grasp test), so a cube knocked off B, dropped on the way or missed at the
grasp is simply re-grasped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from tasks.maniskill.env import as_bool
from tasks.maniskill.experts.motion import (
    CLOSE,
    FINGERS_OPEN,
    OPEN,
    GraspController,
    GraspPoint,
    finger_opening,
    pose_of,
    servo,
    tcp_pose,
    top_down_rotation,
    yaw_of,
)

CUBE = 0.04  # cube edge (m)
CARRY_CLEARANCE = 0.035  # A's bottom this far above B's top while travelling sideways
ALIGNED = 0.004  # xy error (m) of A over B at which A is lowered
RELEASE_XY = 0.012  # xy error (m) at which A may be let go (ManiSkill accepts 3.3 cm)
RELEASE_HEIGHT = 0.006  # A's height above its stacked height at which the gripper opens
RETREAT = 0.08  # rise this far above A after letting go


@dataclass
class StackExpert:
    grasp: GraspController = field(default_factory=GraspController)
    carry_clearance: float = CARRY_CLEARANCE

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.carry_clearance = CARRY_CLEARANCE + float(rng.uniform(-0.01, 0.02))

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        ms = env.unwrapped.ms
        info = env.unwrapped.ms_info
        a, b = pose_of(ms.cubeA), pose_of(ms.cubeB)
        pose = tcp_pose(ms)
        opening = finger_opening(ms)
        grasped = as_bool(info["is_cubeA_grasped"])
        rot = top_down_rotation(pose.closing_yaw)
        stacked_z = b.pos[2] + CUBE
        xy_err = float(np.linalg.norm(a.pos[:2] - b.pos[:2]))

        if as_bool(info["is_cubeA_on_cubeB"]) and not grasped:
            target = np.array([pose.pos[0], pose.pos[1], a.pos[2] + RETREAT])
            return servo(pose, target, rot, OPEN, max_speed=0.3)
        if grasped and opening < FINGERS_OPEN:
            hold = pose.pos - a.pos  # keep the grasp offset while carrying
            if xy_err < RELEASE_XY and a.pos[2] < stacked_z + RELEASE_HEIGHT:
                return servo(pose, pose.pos, rot, OPEN, max_speed=0.1)  # on B: let go
            carry_z = stacked_z + self.carry_clearance
            if xy_err > ALIGNED:
                if a.pos[2] < carry_z - 0.01 and xy_err > 0.02:
                    target_a = np.array([a.pos[0], a.pos[1], carry_z])  # lift clear of B first
                else:
                    target_a = np.array([b.pos[0], b.pos[1], max(carry_z if xy_err > 0.02 else a.pos[2], stacked_z + 0.002)])
            else:
                target_a = np.array([b.pos[0], b.pos[1], stacked_z + 0.001])
            speed = 0.5 if xy_err > 0.03 else 0.2
            return servo(pose, target_a + hold, rot, CLOSE, max_speed=speed, pos_gain=0.8)
        point = GraspPoint(pos=a.pos - [0.0, 0.0, 0.005], yaw=yaw_of(a.rot, 0), yaw_period=np.pi / 2)
        return self.grasp.act(pose, opening, point)
