"""Stage labels phi(w) from privileged simulator state, one function per robosuite task.

Each function takes the raw robosuite environment (`RobosuiteEnv.sim_env`) and returns an
index into the task's `stage_names` (the tuples below, which the task classes reuse). Rules
are checked from the last stage down, so a state gets the furthest stage it satisfies. The
last stage of every task is exactly robosuite's `_check_success()`. Stages are a label of
the *current* state, not a latch: dropping the object sends the label back.
"""

from __future__ import annotations

from typing import Any

import numpy as np

LIFT_STAGES = ("reach", "grasp", "lift")
PICK_PLACE_STAGES = ("reach", "grasp", "transport", "place")
BLOCK_STACK_STAGES = ("reach", "grasp", "lift", "align", "stacked")
NUT_ASSEMBLY_STAGES = ("reach", "grasp", "transport", "align", "inserted")
DOOR_OPEN_STAGES = ("reach", "turn_handle", "swing", "open")

LIFTED = 0.04  # object height above its resting height that counts as lifted (robosuite's lift margin)
HANDLE_REACHED = 0.05  # grip-site distance to the door handle site that counts as "at the handle"
HANDLE_UNLATCHED = 1.2  # |handle angle| (rad) past which the latch starts to clear the frame (measured)
DOOR_SWINGING = 0.02  # hinge angle (rad) past which the door has left its frame
BIN_FLOOR = 0.02  # bin floor top above the bin body's origin (bins_arena.xml)
CAN_REST_HEIGHT = 0.04  # height of the can's body origin above the surface it stands on
NUT_REST_HEIGHT = 0.01  # height of the nut's body origin above the table it lies on


def _grasping(sim_env: Any, obj: Any) -> bool:
    return bool(sim_env._check_grasp(gripper=sim_env.robots[0].gripper, object_geoms=obj))


def _table_z(sim_env: Any) -> float:
    return float(sim_env.model.mujoco_arena.table_offset[2])


def lift_stage(sim_env: Any) -> int:
    """reach: not grasping the cube; grasp: grasping it; lift: cube 4 cm above the table (success)."""
    if sim_env._check_success():
        return 2
    return 1 if _grasping(sim_env, sim_env.cube) else 0


def pick_place_stage(sim_env: Any) -> int:
    """reach; grasp: grasping the can; transport: can lifted 4 cm off the bin floor while grasped or
    over its target quadrant (e.g. just let go, or in the bin with the gripper still near); place:
    success (can in its quadrant of the target bin, gripper away)."""
    if sim_env._check_success():
        return 3
    obj = sim_env.objects[sim_env.object_id]
    pos = np.array(sim_env.sim.data.body_xpos[sim_env.obj_body_id[obj.name]])
    grasping = _grasping(sim_env, obj)
    # robosuite's own quadrant test, at a height inside the bin: "over the target quadrant"
    over_target = not sim_env.not_in_bin(np.array([pos[0], pos[1], sim_env.bin2_pos[2] + 0.05]), sim_env.object_id)
    lifted = pos[2] > sim_env.bin1_pos[2] + BIN_FLOOR + CAN_REST_HEIGHT + LIFTED
    if over_target or (grasping and lifted):
        return 2
    return 1 if grasping else 0


def block_stack_stage(sim_env: Any) -> int:
    """reach; grasp: grasping cube A; lift: cube A lifted 4 cm; align: cube A lifted and within
    2.5 cm (xy) of cube B; stacked: success (A on B, not grasped)."""
    if sim_env._check_success():
        return 4
    data = sim_env.sim.data
    a = np.array(data.body_xpos[sim_env.cubeA_body_id])
    b = np.array(data.body_xpos[sim_env.cubeB_body_id])
    lifted = a[2] > _table_z(sim_env) + LIFTED
    if lifted and np.linalg.norm(a[:2] - b[:2]) < 0.025:
        return 3
    grasping = _grasping(sim_env, sim_env.cubeA)
    if grasping and lifted:
        return 2
    return 1 if grasping else 0


def nut_assembly_stage(sim_env: Any) -> int:
    """reach; grasp: grasping the square nut; transport: nut lifted 4 cm while grasped; align: nut
    within robosuite's 3 cm xy peg tolerance (at any height); inserted: success (nut down
    around the square peg, gripper away)."""
    if sim_env._check_success():
        return 4
    nut = sim_env.nuts[sim_env.nut_id]
    data = sim_env.sim.data
    pos = np.array(data.body_xpos[sim_env.obj_body_id[nut.name]])
    peg = np.array(data.body_xpos[sim_env.peg1_body_id if sim_env.nut_id == 0 else sim_env.peg2_body_id])
    if np.all(np.abs(pos[:2] - peg[:2]) < 0.03):
        return 3
    grasping = _grasping(sim_env, nut)
    if grasping and pos[2] > _table_z(sim_env) + NUT_REST_HEIGHT + LIFTED:
        return 2
    return 1 if grasping else 0


def door_open_stage(sim_env: Any) -> int:
    """reach; turn_handle: grip site within 5 cm of the handle site; swing: lever turned far
    enough (|angle| > 1.2 rad, either way) for the latch to clear the frame, or the door off its
    frame (hinge > 0.02 rad); open: success (hinge > 0.3 rad)."""
    if sim_env._check_success():
        return 3
    data = sim_env.sim.data
    hinge = float(data.qpos[sim_env.hinge_qpos_addr])
    handle = float(data.qpos[sim_env.handle_qpos_addr]) if sim_env.use_latch else 0.0
    if hinge > DOOR_SWINGING or abs(handle) > HANDLE_UNLATCHED:
        return 2
    site = sim_env.robots[0].eef_site_id["right"]
    dist = np.linalg.norm(data.site_xpos[site] - data.site_xpos[sim_env.door_handle_site_id])
    return 1 if dist < HANDLE_REACHED else 0
