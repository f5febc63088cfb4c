"""Block-stack expert: grasp cube A (yaw aligned to its faces), carry it over cube B, lower it
until it rests on B, let go and pull the gripper up (success needs A on B and not grasped)."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from tasks.robosuite.experts.grasping import FINGERS_OPEN, GraspController, GraspPoint, finger_opening
from tasks.robosuite.experts.motion import (
    CLOSE,
    OPEN,
    eef_pose,
    nearest_symmetric_yaw,
    servo,
    top_down_rotation,
    yaw_from_quat_xyzw,
)

CARRY_CLEARANCE = 0.06  # height of A's bottom above B's top while travelling
STACK_GAP = -0.004  # target height of A's bottom above B's top when lowering (presses slightly)
RELEASE_GAP = 0.008  # A is let go once its bottom is this close above B's top
ALIGNED = 0.01  # xy misalignment (m) of A over B at which the funnel lets it reach B
FUNNEL_SLOPE = 1.5  # extra clearance allowed per metre of xy misalignment
RETREAT = 0.12  # how far above A the empty gripper goes after the release
FINGERS_WIDE = 0.075  # finger opening the gripper waits for before rising off A
NEIGHBOUR = 0.12  # distance (m) from A within which cube B constrains the grasp yaw


@dataclass
class BlockStackExpert:
    grasp: GraspController = field(default_factory=GraspController)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim_env = env.unwrapped.sim_env
        data = sim_env.sim.data
        a_pos = np.array(data.body_xpos[sim_env.cubeA_body_id])
        b_pos = np.array(data.body_xpos[sim_env.cubeB_body_id])
        a_half = float(sim_env.cubeA.size[2])
        b_half = float(sim_env.cubeB.size[2])
        pose = eef_pose(sim_env)
        opening = finger_opening(env.unwrapped.raw_obs["robot0_gripper_qpos"])
        grasped = sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=sim_env.cubeA)
        rot = top_down_rotation(pose.finger_yaw)

        b_top = b_pos[2] + b_half
        a_bottom = a_pos[2] - a_half
        xy_err = float(np.linalg.norm(a_pos[:2] - b_pos[:2]))
        lowered = xy_err < 0.015 and a_bottom < b_top + RELEASE_GAP
        resting = xy_err < 0.04 and abs(a_bottom - b_top) < 0.01 and sim_env.check_contact(sim_env.cubeA, sim_env.cubeB)
        # Let go only when lowered onto B's centre (A released near B's edge topples off); once
        # let go, A resting on B (anywhere it stays) is left alone.
        if lowered or (resting and not grasped):
            # Let go, then rise straight up (grasping A would undo the success).
            if opening < FINGERS_WIDE:
                return servo(pose, pose.pos, rot, OPEN)
            # Rise centred over A so the open fingers do not drag it off B.
            target = np.array([a_pos[0], a_pos[1], a_pos[2] + RETREAT])
            return servo(pose, target, rot, OPEN, pos_gain=2.0)
        if grasped and opening < FINGERS_OPEN:
            # Carry A over B and lower it through a funnel: the height A may come down to grows
            # with its xy misalignment over B, so jitter slows the descent instead of undoing it.
            hold = pose.pos - a_pos  # keep the grasp offset while carrying
            clearance = float(np.clip(FUNNEL_SLOPE * (xy_err - ALIGNED), STACK_GAP, CARRY_CLEARANCE))
            target_a = np.array([b_pos[0], b_pos[1], b_top + a_half + clearance])
            if xy_err > 0.04 and a_bottom < b_top + 0.02:
                target_a[:2] = a_pos[:2]  # too low to travel sideways: rise first
            return servo(pose, target_a + hold, rot, CLOSE, pos_gain=3.0)

        a_yaw = yaw_from_quat_xyzw(np.array(data.body_xquat[sim_env.cubeA_body_id])[[1, 2, 3, 0]])
        yaw = _grasp_yaw(a_yaw, pose.finger_yaw, b_pos[:2] - a_pos[:2])
        point = GraspPoint(pos=a_pos, rot=top_down_rotation(yaw), lateral_tolerance=0.015)
        return self.grasp.act(pose, opening, point)


def _grasp_yaw(cube_yaw: float, finger_yaw: float, to_other: np.ndarray) -> float:
    """Finger yaw for grasping a cube across two faces: of the two face pairs, the one whose
    closing axis is across the direction to the other cube when that cube is near (so an open
    finger does not land on it), else the one needing the least wrist rotation."""
    near = nearest_symmetric_yaw(cube_yaw, finger_yaw, np.pi / 2)
    if float(np.linalg.norm(to_other)) > NEIGHBOUR:
        return near
    other = nearest_symmetric_yaw(near + np.pi / 2, finger_yaw, np.pi)
    direction = to_other / np.linalg.norm(to_other)

    def along(yaw: float) -> float:
        return abs(float(np.cos(yaw) * direction[0] + np.sin(yaw) * direction[1]))

    return near if along(near) <= along(other) else other
