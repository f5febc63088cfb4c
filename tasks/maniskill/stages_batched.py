"""Stage labels of every env of a batched ManiSkill environment (`num_envs` scenes, e.g. on the
GPU): the same rules as tasks/maniskill/stages.py, one int per env (np.ndarray of shape (N,)).

tests/test_tasks_maniskill.py checks that each function agrees with its one-env version on
the CPU backend (a batch of one); batches of more than one need the GPU backend and are untested.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from tasks.maniskill.stages import FAUCET_REACHED, FAUCET_TURNING, LIFTED, PEG_ALIGNED, TIP_CONTACT_N, VALVE_ROTATING


def _rows(value: Any, n: int) -> np.ndarray:
    """A per-env ManiSkill value (torch tensor, leading dim N) as an (N, k) float64 array."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, dtype=np.float64).reshape(n, -1)


def _flags(value: Any, n: int) -> np.ndarray:
    return _rows(value, n)[:, 0] > 0.5


def _label(n: int, *rules: tuple[np.ndarray, int]) -> np.ndarray:
    """The furthest stage whose rule holds, rules given from the last stage down; 0 otherwise."""
    out = np.zeros(n, dtype=np.int64)
    decided = np.zeros(n, dtype=bool)
    for holds, stage in rules:
        take = holds & ~decided
        out[take] = stage
        decided |= take
    return out


def _const(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, dtype=np.float64).reshape(-1)


def _pick(ms: Any, info: Mapping[str, Any], obj: Any, rest_z: np.ndarray | float) -> np.ndarray:
    n = int(ms.num_envs)
    grasped = _flags(info["is_grasped"], n)
    lifted = _rows(obj.pose.p, n)[:, 2] > rest_z + LIFTED
    return _label(n, (_flags(info["success"], n), 3), ((grasped & lifted) | _flags(info["is_obj_placed"], n), 2), (grasped, 1))


def pick_cube_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    return _pick(ms, info, ms.cube, float(_const(ms.cube_half_size)[0]))


def pick_ycb_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    n = int(ms.num_envs)
    rest_z = _rows(ms.object_zs, n)[:, 0] if hasattr(ms, "object_zs") else 0.0
    return _pick(ms, info, ms.obj, rest_z)


def stack_cube_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    n = int(ms.num_envs)
    a, b = _rows(ms.cubeA.pose.p, n), _rows(ms.cubeB.pose.p, n)
    half = _const(ms.cube_half_size)
    lifted = a[:, 2] > half[2] + LIFTED
    xy_tolerance = float(np.linalg.norm(half[:2])) + 0.005
    aligned = (lifted & (np.linalg.norm(a[:, :2] - b[:, :2], axis=1) <= xy_tolerance)) | _flags(info["is_cubeA_on_cubeB"], n)
    grasped = _flags(info["is_cubeA_grasped"], n)
    return _label(n, (_flags(info["success"], n), 4), (aligned, 3), (grasped & lifted, 2), (grasped, 1))


def peg_insertion_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    n = int(ms.num_envs)
    goal_inv = ms.goal_pose.inv()
    head = _rows((goal_inv * ms.peg_head_pose).p, n)
    centre = _rows((goal_inv * ms.peg.pose).p, n)
    aligned = np.maximum(np.linalg.norm(head[:, 1:], axis=1), np.linalg.norm(centre[:, 1:], axis=1)) < PEG_ALIGNED
    grasped = _flags(ms.agent.is_grasping(ms.peg, max_angle=20), n)
    return _label(n, (_flags(info["success"], n), 3), (aligned, 2), (grasped, 1))


def rotate_valve_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    n = int(ms.num_envs)
    rotation = _rows(info["valve_rotation"], n)[:, 0] * _rows(ms.rotate_direction, n)[:, 0]
    touching = np.zeros(n, dtype=bool)
    for link in ms.agent.tip_links:
        touching |= np.linalg.norm(_rows(link.get_net_contact_forces(), n)[:, :3], axis=1) > TIP_CONTACT_N
    return _label(n, (_flags(info["success"], n), 3), (rotation > VALVE_ROTATING, 2), (touching, 1))


def turn_faucet_stages(ms: Any, info: Mapping[str, Any]) -> np.ndarray:
    n = int(ms.num_envs)
    turned = _rows(ms.current_angle - ms.init_angle, n)[:, 0]
    target = _rows(ms.target_angle_diff, n)[:, 0]
    turning = (target > 0) & (turned / np.where(target > 0, target, 1.0) > FAUCET_TURNING)
    dist = np.linalg.norm(_rows(ms.agent.tcp.pose.p, n)[:, :3] - _rows(ms.target_link_pos, n)[:, :3], axis=1)
    return _label(n, (_flags(info["success"], n), 3), (turning, 2), (dist < FAUCET_REACHED, 1))
