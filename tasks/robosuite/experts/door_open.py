"""Door expert: grasp the lever handle from the front (fingers closing vertically on the bar),
turn the lever until the latch clears the frame, then swing the door open about its hinge and
hold it there, turning the lever back on the way.

Every target is computed from the latch body's current frame, so the gripper follows the lever
as it turns and the door as it swings, and re-grasps from wherever it lost the handle. The
door's hinge is almost frictionless (robosuite sets damping 0.1, no friction loss), so a door
that is let go keeps drifting or bounces off its 0.4 rad limit; the expert therefore keeps
hold of the handle and servos the door angle to `HOLD_AT` instead of letting go.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from tasks.robosuite.experts.grasping import GraspController, GraspPoint, finger_opening
from tasks.robosuite.experts.motion import CLOSE, eef_pose, nearest_finger_flip, servo

GRASP_LEVER = 0.10  # where along the lever (m from the latch axis) the bar is grasped
BAR_OFFSET = -0.10  # the bar's offset from the latch axis along the latch frame's y (door_lock.xml)
UNLATCHED = 1.25  # |handle angle| (rad) beyond which the latch clears the frame (measured)
TURN_TO = 1.32  # |handle angle| the expert turns the lever to (joint limit 1.57)
TURN_LEAD = 0.25  # how far ahead along the lever's arc (rad) the turning target is placed
TURN_BACK_TO = 0.0  # |handle angle| the lever is turned back to once the door is clear
CLEAR = 0.2  # hinge angle (rad) beyond which the lever can be turned back without catching
HOLD_AT = 0.5  # hinge angle the expert swings the door towards: past the 0.4 limit, so it is held pressed there
SWING_LEAD = 0.12  # how far ahead about the hinge (rad) the swinging target is placed
HOLDING_OPENING = (0.015, 0.055)  # finger opening range of fingers closed on the bar
HANDLE_GEOMS = ["Door_handle"]


@dataclass
class DoorOpenExpert:
    grasp: GraspController = field(default_factory=GraspController)
    lever: float = GRASP_LEVER

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.grasp.reset()
        self.lever = GRASP_LEVER + float(rng.uniform(-0.01, 0.01))

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim_env = env.unwrapped.sim_env
        data, model = sim_env.sim.data, sim_env.sim.model
        latch = model.body_name2id(sim_env.door.latch_body)
        latch_pos = np.array(data.xpos[latch])
        latch_rot = np.array(data.xmat[latch]).reshape(3, 3)
        handle = float(data.qpos[sim_env.handle_qpos_addr])
        hinge = float(data.qpos[sim_env.hinge_qpos_addr])
        hinge_anchor = np.array(data.xanchor[model.joint_name2id(sim_env.door.hinge_joint)])
        pose = eef_pose(sim_env)
        opening = finger_opening(env.unwrapped.raw_obs["robot0_gripper_qpos"])

        current = self._bar_pose(latch_pos, latch_rot, pose.rot)
        grasped = sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=HANDLE_GEOMS)
        # A pad may lose contact for a step while the bar turns in the fingers: closed (not
        # shut) fingers at the bar still count as holding it.
        closed_on_bar = HOLDING_OPENING[0] < opening < HOLDING_OPENING[1]
        at_bar = float(np.linalg.norm(pose.pos - current.pos)) < 0.04
        if not (closed_on_bar and (grasped or at_bar)):
            return self.grasp.act(pose, opening, current)

        # Lever: turn it while the latch may still catch the frame, then turn it back (a lever
        # released while turned snaps back, and the latch's inertia swings the door).
        direction = self._turn_direction(handle, float(env.unwrapped.raw_obs["robot0_joint_pos"][6]))
        goal = TURN_TO if hinge < CLEAR else TURN_BACK_TO
        turn = direction * float(np.clip(goal - abs(handle), -TURN_LEAD, TURN_LEAD))
        turned_rot = latch_rot @ Rotation.from_rotvec([0.0, turn, 0.0]).as_matrix()
        # Door: once unlatched (or clear of the frame), swing the latch frame about the hinge
        # towards HOLD_AT. Pulling earlier wedges the latch tip against the frame.
        swing = 0.0
        if abs(handle) > UNLATCHED or hinge > CLEAR:
            swing = float(np.clip(HOLD_AT - hinge, -SWING_LEAD, SWING_LEAD))
        about_hinge = Rotation.from_rotvec([0.0, 0.0, swing]).as_matrix()
        swung_latch = hinge_anchor + about_hinge @ (latch_pos - hinge_anchor)
        target = self._bar_pose(swung_latch, about_hinge @ turned_rot, pose.rot)
        return servo(pose, target.pos, target.rot, CLOSE, pos_gain=1.5)

    @staticmethod
    def _turn_direction(handle: float, wrist: float) -> float:
        """The latch opens either way. Keep turning the way the lever already leans; from rest,
        turn it the way that rolls the wrist (joint 7, which turns the gripper about its approach
        axis in the same sense as a positive handle angle) away from its +-2.9 rad limit."""
        if abs(handle) > 0.1:
            return 1.0 if handle > 0 else -1.0
        return -1.0 if wrist > 0 else 1.0

    def _bar_pose(self, latch_pos: np.ndarray, latch_rot: np.ndarray, current_rot: np.ndarray) -> GraspPoint:
        """Grasp pose on the bar of a latch frame: fingers close along the frame's z (across the
        bar), the approach is along its y (towards the door)."""
        pos = latch_pos + latch_rot @ np.array([self.lever, BAR_OFFSET, 0.0])
        rot = np.stack([latch_rot[:, 2], latch_rot[:, 0], latch_rot[:, 1]], axis=1)
        return GraspPoint(pos=pos, rot=nearest_finger_flip(rot, current_rot), hover=0.08)
