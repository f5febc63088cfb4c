"""Lift expert: grasp the cube (yaw aligned to its faces) and raise it well above the table."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from tasks.robosuite.experts.grasping import GraspController, GraspPoint, finger_opening
from tasks.robosuite.experts.motion import (
    CLOSE,
    eef_pose,
    nearest_symmetric_yaw,
    servo,
    top_down_rotation,
    yaw_from_quat_xyzw,
)

LIFT_HEIGHT = 0.15  # metres above the table top (success needs 0.04)


@dataclass
class LiftExpert:
    grasp: GraspController = field(default_factory=GraspController)
    lift_height: float = LIFT_HEIGHT

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.lift_height = LIFT_HEIGHT + float(rng.uniform(-0.02, 0.03))

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim_env = env.unwrapped.sim_env
        data = sim_env.sim.data
        cube_pos = np.array(data.body_xpos[sim_env.cube_body_id])
        cube_yaw = yaw_from_quat_xyzw(np.array(data.body_xquat[sim_env.cube_body_id])[[1, 2, 3, 0]])
        pose = eef_pose(sim_env)
        opening = finger_opening(env.unwrapped.raw_obs["robot0_gripper_qpos"])
        grasped = sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=sim_env.cube)
        if grasped and opening < 0.06:
            table_z = sim_env.model.mujoco_arena.table_offset[2]
            target = np.array([cube_pos[0], cube_pos[1], table_z + self.lift_height])
            return servo(pose, target + (pose.pos - cube_pos) * [0, 0, 1], top_down_rotation(pose.finger_yaw), CLOSE)
        yaw = nearest_symmetric_yaw(cube_yaw, pose.finger_yaw, np.pi / 2)  # the cube's faces repeat every 90 deg
        point = GraspPoint(pos=cube_pos, rot=top_down_rotation(yaw))
        return self.grasp.act(pose, opening, point)
