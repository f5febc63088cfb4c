"""Square-nut expert: grasp the nut by its handle, lift it over the square peg, turn it so its
square hole lines up with the peg, lower it down the peg, let go and pull the gripper away
(robosuite's success needs the nut down around the peg and the gripper clear of it)."""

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

HANDLE_GRASP = 0.064  # grasp point along the handle, from the nut centre (handle spans 0.029-0.079)
PEG_HALF_HEIGHT = 0.1  # the pegs are 0.2 m tall boxes/cylinders centred on their body (pegs_arena.xml)
CARRY_CLEARANCE = 0.05  # height of the nut's centre above the peg top while travelling
ALIGNED = 0.004  # xy misalignment (m) of the nut over the peg at which the funnel lets it down
YAW_ALIGNED = 0.08  # yaw misalignment (rad, modulo 90 deg) tolerated on the way down
FUNNEL_SLOPE = 3.0  # extra height allowed per metre of xy misalignment
INSERTED = 0.035  # nut centre height above the table at which it is let go (success < 0.05)
RETREAT = 0.15  # how far above the peg top the empty gripper goes after the release


@dataclass
class NutAssemblyExpert:
    grasp: GraspController = field(default_factory=GraspController)

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim_env = env.unwrapped.sim_env
        data, model = sim_env.sim.data, sim_env.sim.model
        nut = sim_env.nuts[sim_env.nut_id]
        body = sim_env.obj_body_id[nut.name]
        nut_pos = np.array(data.body_xpos[body])
        nut_yaw = yaw_from_quat_xyzw(np.array(data.body_xquat[body])[[1, 2, 3, 0]])
        handle = np.array(data.site_xpos[model.site_name2id(nut.important_sites["handle"])])
        peg = np.array(data.body_xpos[sim_env.peg1_body_id if sim_env.nut_id == 0 else sim_env.peg2_body_id])
        peg_top = peg[2] + PEG_HALF_HEIGHT
        table_z = float(sim_env.table_offset[2])
        pose = eef_pose(sim_env)
        opening = finger_opening(env.unwrapped.raw_obs["robot0_gripper_qpos"])
        grasped = sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=nut.contact_geoms)

        xy_err = float(np.linalg.norm(nut_pos[:2] - peg[:2]))
        around_peg = xy_err < 0.025 and nut_pos[2] < peg_top - 0.02
        if around_peg and (nut_pos[2] < table_z + INSERTED or not grasped):
            # Down the peg: let go, then rise straight up and away.
            rot = top_down_rotation(pose.finger_yaw)
            if opening < FINGERS_OPEN:
                return servo(pose, pose.pos, rot, OPEN)
            return servo(pose, np.array([pose.pos[0], pose.pos[1], peg_top + RETREAT]), rot, OPEN)

        if grasped and opening < FINGERS_OPEN:
            # Turn the nut's square onto the peg's (90 deg symmetric) and place its centre over
            # the peg; the gripper holds the handle, so targets are moved by the hold offset.
            yaw_err = _placing_yaw(nut_yaw) - nut_yaw
            turn = np.array([[np.cos(yaw_err), -np.sin(yaw_err)], [np.sin(yaw_err), np.cos(yaw_err)]])
            offset_xy = turn @ (pose.pos[:2] - nut_pos[:2])  # grip site relative to the nut, once turned
            offset_z = pose.pos[2] - nut_pos[2]
            # Funnel: misaligned, the nut hovers above the peg top (higher the worse it is);
            # aligned, or already threaded on the peg, it is driven down to below the release height.
            misalignment = FUNNEL_SLOPE * max(xy_err - ALIGNED, 0.0) + 0.3 * max(abs(yaw_err) - YAW_ALIGNED, 0.0)
            threaded = xy_err < 0.015 and nut_pos[2] < peg_top
            if misalignment == 0.0 or threaded:
                nut_z = table_z + INSERTED - 0.01
            else:
                nut_z = peg_top + min(misalignment, CARRY_CLEARANCE)
            target = np.array([peg[0] + offset_xy[0], peg[1] + offset_xy[1], nut_z + offset_z])
            if xy_err > 0.04 and nut_pos[2] < peg_top - 0.01:
                target[:2] = pose.pos[:2]  # too low to travel sideways: rise first
                target[2] = peg_top + CARRY_CLEARANCE + offset_z
            rot = top_down_rotation(pose.finger_yaw + yaw_err)
            return servo(pose, target, rot, CLOSE, pos_gain=2.5)

        # Grasp the handle across its width (fingers close along the nut's y axis), towards its
        # outer end: the ring's side next to the handle is wider than the open fingers.
        yaw = nearest_symmetric_yaw(nut_yaw + np.pi / 2, pose.finger_yaw, np.pi)
        outward = np.array([np.cos(nut_yaw), np.sin(nut_yaw), 0.0])
        grasp_pos = nut_pos + outward * HANDLE_GRASP
        grasp_pos[2] = handle[2]
        point = GraspPoint(pos=grasp_pos, rot=top_down_rotation(yaw), hover=0.10, lateral_tolerance=0.007)
        return self.grasp.act(pose, opening, point)


def _placing_yaw(nut_yaw: float) -> float:
    """The nut yaw to insert with: square to the peg (a multiple of 90 deg), with the handle (the
    nut's +x, where the gripper holds it) not pointing away from the robot, since the peg is near
    the edge of the Panda's reach; of those, the one closest to the current yaw."""
    candidates = [nearest_symmetric_yaw(k * np.pi / 2, nut_yaw, 2 * np.pi) for k in range(4)]
    reachable = [yaw for yaw in candidates if np.cos(yaw) < 0.5]
    return min(reachable, key=lambda yaw: abs(yaw - nut_yaw))
