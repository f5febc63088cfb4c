"""PickPlaceCan expert: grasp the can in the left bin, carry it over the walls, drop it in its
target quadrant of the right bin, and pull the gripper away (success needs the gripper clear)."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from tasks.robosuite.experts.grasping import FINGERS_OPEN, GraspController, GraspPoint, finger_opening
from tasks.robosuite.experts.motion import CLOSE, OPEN, eef_pose, nearest_symmetric_yaw, servo, top_down_rotation

CARRY_CLEARANCE = 0.16  # carry height of the can's centre above the bin floor (walls are 8 cm)
RELEASE_CLEARANCE = 0.09  # height of the can's centre above the bin floor when it is let go
RETREAT_CLEARANCE = 0.25  # where the empty gripper goes after the drop
# The can's target quadrant reaches to the edge of the Panda's workspace (its centre is ~0.86 m
# from the base), so the can is dropped near the quadrant's corner closest to the robot.
DROP_INSET = np.array([0.05, 0.06])  # drop point inside the quadrant's low-x, low-y corner
RELEASE_MARGIN = 0.035  # how far inside the quadrant the can must be to be let go


@dataclass
class PickPlaceExpert:
    grasp: GraspController = field(default_factory=GraspController)
    drop_offset: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.drop_offset = rng.uniform(-0.01, 0.01, size=2)

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim_env = env.unwrapped.sim_env
        data = sim_env.sim.data
        obj = sim_env.objects[sim_env.object_id]
        body = sim_env.obj_body_id[obj.name]
        can_pos = np.array(data.body_xpos[body])
        can_axis = Rotation.from_quat(np.array(data.body_xquat[body])[[1, 2, 3, 0]]).as_matrix()[:, 2]
        floor_z = float(sim_env.bin2_pos[2]) + 0.02
        quadrant_low, quadrant_high = _target_quadrant(sim_env)
        goal_xy = quadrant_low + DROP_INSET + self.drop_offset
        pose = eef_pose(sim_env)
        opening = finger_opening(env.unwrapped.raw_obs["robot0_gripper_qpos"])
        grasped = sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=obj)
        rot = top_down_rotation(pose.finger_yaw)
        hold = pose.pos - can_pos  # keep the grasp offset while carrying

        over_goal = bool(np.all(can_pos[:2] > quadrant_low + RELEASE_MARGIN) and np.all(can_pos[:2] < quadrant_high - RELEASE_MARGIN))
        in_target_bin = not sim_env.not_in_bin(can_pos, sim_env.object_id)
        if over_goal and can_pos[2] < floor_z + RELEASE_CLEARANCE + 0.03 and (grasped or opening < FINGERS_OPEN):
            return servo(pose, pose.pos + [0.0, 0.0, 0.01], rot, OPEN, max_speed=0.3)
        if in_target_bin and not grasped:
            target = np.array([pose.pos[0], pose.pos[1], floor_z + RETREAT_CLEARANCE])
            return servo(pose, target, rot, OPEN)
        if grasped and opening < FINGERS_OPEN:
            carry_z = floor_z + CARRY_CLEARANCE
            xy_err = float(np.linalg.norm(can_pos[:2] - goal_xy))
            if xy_err > 0.03:
                if can_pos[2] < carry_z - 0.05:
                    target_can = np.array([can_pos[0], can_pos[1], carry_z])  # clear the walls first
                else:
                    target_can = np.array([goal_xy[0], goal_xy[1], carry_z])
            else:
                target_can = np.array([goal_xy[0], goal_xy[1], floor_z + RELEASE_CLEARANCE])
            return servo(pose, target_can + hold, rot, CLOSE, max_speed=1.5)

        tipped = abs(can_axis[2]) < 0.7
        # An upright can is round: keep the current yaw. A tipped one is grasped across its axis.
        yaw = float(np.arctan2(can_axis[1], can_axis[0]) + np.pi / 2) if tipped else pose.finger_yaw
        yaw = nearest_symmetric_yaw(yaw, pose.finger_yaw, np.pi)
        point = GraspPoint(pos=can_pos + [0.0, 0.0, 0.0 if tipped else 0.005], rot=top_down_rotation(yaw), hover=0.12)
        return self.grasp.act(pose, opening, point)


def _target_quadrant(sim_env) -> tuple[np.ndarray, np.ndarray]:
    """xy bounds of the object's target quadrant of bin 2, as robosuite's `not_in_bin` computes them."""
    low = np.array(sim_env.bin2_pos[:2], dtype=float)
    half = np.array(sim_env.bin_size[:2], dtype=float) / 2
    bin_id = sim_env.object_id
    if bin_id in (0, 2):
        low[0] -= half[0]
    if bin_id < 2:
        low[1] -= half[1]
    return low, low + half
