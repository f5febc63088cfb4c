"""Primitive views of the robosuite tasks, for MAPLE-style methods (harness/primitive_view.py).

`make_primitive_view(task_name, env)` describes a task env for behaviour primitives:

- the grip-site position, `robot0_eef_pos`, and orientation, `robot0_eef_quat`, in the flat
  observation (right after the task-specific `object` block; tasks/README.md);
- the OSC_POSE action layout: translation 0:3 (0.05 m a unit), axis-angle 3:6 (0.5 rad a unit),
  gripper 6; and the frame of `robot0_eef_quat` pointing straight down with finger yaw 0, measured
  once from the simulator (robosuite's quaternion is of a frame turned 90 deg about the approach
  axis from the grip site's);
- a workspace box per task (world metres, below) that primitive parameters in [-1, 1] map into;
- affordance keypoints per primitive from privileged state, read at the moment they are asked for:

  | task | grasp | push | reach |
  |---|---|---|---|
  | lift | cube | cube | cube |
  | block_stack | cube A | cube A | 5 cm above cube B |
  | nut_assembly | the nut's handle site | the nut's handle site | 5 cm above its peg's top |
  | door_open | the handle site | the handle site | the handle site |
  | pick_place | the can | the can | 10 cm above the centre of the can's target quadrant |

  atomic and release have no keypoints (no affordance penalty). A keypoint's box is +-3 cm on
  every axis.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from harness.primitive_view import PrimitiveView
from tasks.robosuite.experts.motion import POS_SCALE, ROT_SCALE, eef_pose, top_down_rotation

KEYPOINT_BOX = np.full(3, 0.03)
ABOVE_B = 0.05  # block_stack: reach keypoint above cube B's centre
ABOVE_PEG = 0.05  # nut_assembly: reach keypoint above the peg's top
PEG_HALF_HEIGHT = 0.1
ABOVE_BIN = 0.10  # pick_place: reach keypoint above the bin floor

# workspace boxes (world metres): (low, high)
WORKSPACES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "lift": ((-0.15, -0.15, 0.80), (0.15, 0.15, 1.0)),
    "block_stack": ((-0.15, -0.15, 0.80), (0.15, 0.15, 1.0)),
    "nut_assembly": ((-0.25, -0.3, 0.82), (0.35, 0.3, 1.12)),
    "door_open": ((-0.35, -0.45, 0.85), (0.10, 0.05, 1.25)),
    "pick_place": ((-0.10, -0.45, 0.80), (0.30, 0.50, 1.15)),
}


def _body(sim_env: Any, body_id: int) -> np.ndarray:
    return np.array(sim_env.sim.data.body_xpos[body_id], dtype=np.float64)


def _site(sim_env: Any, name: str) -> np.ndarray:
    return np.array(sim_env.sim.data.site_xpos[sim_env.sim.model.site_name2id(name)], dtype=np.float64)


def _same(point: np.ndarray, *primitives: str) -> dict[str, np.ndarray]:
    return {name: point[None] for name in primitives}


def lift_keypoints(sim_env: Any) -> dict[str, np.ndarray]:
    return _same(_body(sim_env, sim_env.cube_body_id), "grasp", "push", "reach")


def block_stack_keypoints(sim_env: Any) -> dict[str, np.ndarray]:
    cube_a = _body(sim_env, sim_env.cubeA_body_id)
    cube_b = _body(sim_env, sim_env.cubeB_body_id)
    return _same(cube_a, "grasp", "push") | {"reach": (cube_b + [0.0, 0.0, ABOVE_B])[None]}


def nut_assembly_keypoints(sim_env: Any) -> dict[str, np.ndarray]:
    nut = sim_env.nuts[sim_env.nut_id]
    handle = _site(sim_env, nut.important_sites["handle"])
    peg = _body(sim_env, sim_env.peg1_body_id if int(sim_env.nut_id) == 0 else sim_env.peg2_body_id)
    return _same(handle, "grasp", "push") | {"reach": (peg + [0.0, 0.0, PEG_HALF_HEIGHT + ABOVE_PEG])[None]}


def door_open_keypoints(sim_env: Any) -> dict[str, np.ndarray]:
    return _same(np.array(sim_env.sim.data.site_xpos[sim_env.door_handle_site_id], dtype=np.float64), "grasp", "push", "reach")


def pick_place_keypoints(sim_env: Any) -> dict[str, np.ndarray]:
    can = _body(sim_env, sim_env.obj_body_id[sim_env.obj_to_use])
    target = np.array(sim_env.target_bin_placements[sim_env.object_id], dtype=np.float64)
    target[2] = float(sim_env.bin2_pos[2]) + ABOVE_BIN
    return _same(can, "grasp", "push") | {"reach": target[None]}


KEYPOINTS: dict[str, Callable[[Any], dict[str, np.ndarray]]] = {
    "lift": lift_keypoints,
    "block_stack": block_stack_keypoints,
    "nut_assembly": nut_assembly_keypoints,
    "door_open": door_open_keypoints,
    "pick_place": pick_place_keypoints,
}


def down_rotation(robosuite_env: Any) -> np.ndarray:
    """The `robot0_eef_quat` frame pointing straight down with finger yaw 0: the grip site's
    top-down rotation times the (constant) offset between the site frame and the quaternion's."""
    site = eef_pose(robosuite_env.sim_env).rot
    quat = Rotation.from_quat(np.asarray(robosuite_env.raw_obs["robot0_eef_quat"], dtype=np.float64)).as_matrix()
    return top_down_rotation(0.0) @ (site.T @ quat)


def make_primitive_view(task_name: str, env: gym.Env) -> PrimitiveView:
    """The primitive view of a robosuite task's env (see the module docstring)."""
    if task_name not in KEYPOINTS:
        raise NotImplementedError(f"task {task_name!r} offers no primitive view (robosuite primitive views: {', '.join(KEYPOINTS)})")
    raw = env.unwrapped
    start = int(raw.obs_key_sizes[0])
    low, high = WORKSPACES[task_name]
    keypoints = KEYPOINTS[task_name]
    return PrimitiveView(
        eef_pos=slice(start, start + 3),
        pos_action=slice(0, 3),
        pos_scale=POS_SCALE,
        workspace_low=np.array(low, np.float64),
        workspace_high=np.array(high, np.float64),
        keypoints=lambda: keypoints(raw.sim_env),
        keypoint_box=KEYPOINT_BOX.copy(),
        act_dim=int(env.action_space.shape[0]),
        eef_quat=slice(start + 3, start + 7),
        down_rotation=down_rotation(raw),
        rot_action=slice(3, 6),
        rot_scale=ROT_SCALE,
        gripper_action=6,
    )
