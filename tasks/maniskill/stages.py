"""Stage labels phi(w) from privileged ManiSkill state, one function per ManiSkill task.

Each function takes the ManiSkill BaseEnv (`ManiSkillEnv.ms`) and the info dict of ManiSkill's
`evaluate()` at this step, and returns an index into the task's stage names (the tuples below,
which the task classes reuse). Rules are checked from the last stage down, so a state gets the
furthest stage it satisfies; the last stage of every task is exactly ManiSkill's `success`.
Stages label the *current* state, not a latch: dropping the object sends the label back.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from tasks.maniskill.env import as_bool

PICK_STAGES = ("reach", "grasp", "lift_to_goal", "placed")
STACK_STAGES = ("reach", "grasp", "lift", "align", "placed")
PEG_STAGES = ("reach", "grasp", "align", "inserted")
VALVE_STAGES = ("reach", "contact", "rotating", "turned")
FAUCET_STAGES = ("reach", "contact", "turning", "turned")

LIFTED = 0.01  # object height (m) above its resting height that counts as lifted (PickCube goals start at the cube's height)
PEG_ALIGNED = 0.01  # yz distance (m) of the peg's head and centre to the hole's axis: ManiSkill's "pre-inserted"
VALVE_ROTATING = 0.1  # rad of valve rotation in the commanded direction that counts as "rotation initiated"
TIP_CONTACT_N = 0.05  # net contact force (N) on a fingertip that counts as touching
FAUCET_REACHED = 0.05  # tcp distance (m) to the faucet handle's centre of mass that counts as "at the handle"
FAUCET_TURNING = 0.1  # fraction of the target angle turned that counts as "turning"


def _np(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, dtype=np.float64)


def pos(entity: Any) -> np.ndarray:
    """World position of a ManiSkill actor / link (batch of one)."""
    return _np(entity.pose.p).reshape(-1, 3)[0]


def pick_cube_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """reach; grasp: cube grasped; lift_to_goal: cube grasped and lifted 1 cm, or at the goal;
    placed: success (cube within 2.5 cm of the goal and the robot static)."""
    if as_bool(info["success"]):
        return 3
    grasped = as_bool(info["is_grasped"])
    lifted = pos(ms.cube)[2] > float(ms.cube_half_size) + LIFTED
    if (grasped and lifted) or as_bool(info["is_obj_placed"]):
        return 2
    return 1 if grasped else 0


def pick_ycb_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """As pick_cube, for the YCB object (resting height from ManiSkill's `object_zs`)."""
    if as_bool(info["success"]):
        return 3
    grasped = as_bool(info["is_grasped"])
    rest_z = float(_np(ms.object_zs).reshape(-1)[0]) if hasattr(ms, "object_zs") else 0.0
    lifted = pos(ms.obj)[2] > rest_z + LIFTED
    if (grasped and lifted) or as_bool(info["is_obj_placed"]):
        return 2
    return 1 if grasped else 0


def stack_cube_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """reach; grasp: cube A grasped; lift: cube A grasped and lifted 1 cm; align: cube A lifted
    (or resting on B) within ManiSkill's xy tolerance over cube B; placed: success (A on B,
    static, released)."""
    if as_bool(info["success"]):
        return 4
    a, b = pos(ms.cubeA), pos(ms.cubeB)
    half = float(_np(ms.cube_half_size).reshape(-1)[2])
    lifted = a[2] > half + LIFTED
    xy_tolerance = float(np.linalg.norm(_np(ms.cube_half_size).reshape(-1)[:2])) + 0.005
    if (lifted and np.linalg.norm(a[:2] - b[:2]) <= xy_tolerance) or as_bool(info["is_cubeA_on_cubeB"]):
        return 3
    grasped = as_bool(info["is_cubeA_grasped"])
    if grasped and lifted:
        return 2
    return 1 if grasped else 0


def peg_yz_errors(ms: Any) -> tuple[float, float]:
    """yz distances of the peg's head and of its centre to the hole axis (ManiSkill's pre-insertion test)."""
    goal_inv = ms.goal_pose.inv()
    head = _np((goal_inv * ms.peg_head_pose).p).reshape(-1)
    centre = _np((goal_inv * ms.peg.pose).p).reshape(-1)
    return float(np.linalg.norm(head[1:])), float(np.linalg.norm(centre[1:]))


def peg_insertion_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """reach; grasp: peg grasped; align: peg head and centre within 1 cm of the hole axis;
    inserted: success (peg head 1.5 cm inside the hole)."""
    if as_bool(info["success"]):
        return 3
    if max(peg_yz_errors(ms)) < PEG_ALIGNED:
        return 2
    return 1 if as_bool(ms.agent.is_grasping(ms.peg, max_angle=20)) else 0


def valve_rotation(ms: Any, info: Mapping[str, Any]) -> float:
    """Valve rotation since reset in the commanded direction (rad)."""
    return float(_np(info["valve_rotation"]).reshape(-1)[0] * _np(ms.rotate_direction).reshape(-1)[0])


def fingertips_touching(ms: Any) -> bool:
    for link in ms.agent.tip_links:
        if float(np.linalg.norm(_np(link.get_net_contact_forces()).reshape(-1, 3)[0])) > TIP_CONTACT_N:
            return True
    return False


def rotate_valve_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """reach; contact: a fingertip touches something (the valve: nothing else is in reach);
    rotating: valve turned 0.1 rad in the commanded direction; turned: success."""
    if as_bool(info["success"]):
        return 3
    if valve_rotation(ms, info) > VALVE_ROTATING:
        return 2
    return 1 if fingertips_touching(ms) else 0


def turn_faucet_stage(ms: Any, info: Mapping[str, Any]) -> int:
    """reach; contact: tcp within 5 cm of the handle link's centre of mass; turning: 10% of the
    target angle turned; turned: success."""
    if as_bool(info["success"]):
        return 3
    turned = float(_np(ms.current_angle - ms.init_angle).reshape(-1)[0])
    target = float(_np(ms.target_angle_diff).reshape(-1)[0])
    if target > 0 and turned / target > FAUCET_TURNING:
        return 2
    dist = float(np.linalg.norm(pos(ms.agent.tcp) - _np(ms.target_link_pos).reshape(-1)[:3]))
    return 1 if dist < FAUCET_REACHED else 0
