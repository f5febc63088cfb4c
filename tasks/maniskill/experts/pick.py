"""Pick experts (PickCube, PickSingleYCB): grasp the object top-down, carry it to the goal, hold still.

ManiSkill's success needs the object within 2.5 cm of the goal *and* the robot static, so the
carry servo slows down near the goal and then holds. Closed-loop: every step re-decides from
privileged state (object pose, TCP pose, finger opening, ManiSkill's grasp test), so a dropped
object is re-grasped and a perturbed arm resumes from wherever it is.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from tasks.maniskill.env import as_bool
from tasks.maniskill.experts.motion import (
    CLOSE,
    FINGERS_OPEN,
    GraspController,
    GraspPoint,
    finger_opening,
    pose_of,
    servo,
    tcp_pose,
    to_numpy,
    top_down_rotation,
    yaw_of,
)

CARRY_SPEED = 0.5  # action units (1.0 = 10 cm per step)
SETTLE_DISTANCE = 0.03  # within this distance of the goal the carry servo slows down


@dataclass
class PickExpert:
    """`object_attr`: the ManiSkill env attribute of the object (`cube` or `obj`)."""

    object_attr: str = "cube"
    grasp_depth: float = 0.005  # grasp this far below the object's centre (box objects)
    grasp: GraspController = field(default_factory=GraspController)
    goal_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.goal_offset = rng.uniform(-0.004, 0.004, size=3)  # small per-episode variety inside the 2.5 cm goal

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        ms = env.unwrapped.ms
        obj = pose_of(getattr(ms, self.object_attr))
        goal = to_numpy(ms.goal_site.pose.p).reshape(-1)[:3] + self.goal_offset
        pose = tcp_pose(ms)
        opening = finger_opening(ms)
        grasped = as_bool(env.unwrapped.ms_info["is_grasped"])
        if grasped and opening < FINGERS_OPEN:
            hold = pose.pos - obj.pos  # keep the grasp offset while carrying
            dist = float(np.linalg.norm(obj.pos - goal))
            speed = CARRY_SPEED if dist > SETTLE_DISTANCE else 0.2
            return servo(pose, goal + hold, top_down_rotation(pose.closing_yaw), CLOSE, max_speed=speed, pos_gain=0.8)
        point = GraspPoint(pos=obj.pos - [0.0, 0.0, self.grasp_depth], yaw=yaw_of(obj.rot, 0), yaw_period=np.pi / 2)
        return self.grasp.act(pose, opening, point)
