"""The simulated twins of the real-robot tasks on the myCobot 280 model (tasks/twin/model.py), in
plain MuJoCo: `TwinTargetGraspEnv` (Target Grasping) and `TwinHighShelfEnv` (High-Shelf
Placement, see its docstring), over `TwinArmEnv` (the arm, its IK tracking and observations).
Contract: harness/task_api.py. Target Grasp:

- Action Box(-1, 1, (7,)) with the real adapter's meaning (tasks/mycobot/env.py): [dx, dy, dz] x
  10 mm and [drx, dry, drz] x 5 deg per step (world axes) added to the commanded grip-site target,
  clipped to the workspace box; a[6] the gripper (-1 open, +1 closed, linear between). The
  target is tracked the way the vendor controller tracks `send_coords`: damped-least-squares
  inverse kinematics on MuJoCo's site Jacobian (`mj_jacSite`, warm-started, 8 iterations a step)
  gives joint targets for the joint position servos. 10 Hz control, 50 physics steps of 2 ms.
- Observation (flat float32, alphabetical keys): `ee_pos` 3 (m), `ee_rot` 6 (sin, cos of the grip
  site's xyz Euler angles), `gripper` 1 (opening 0..1), `joint_angles` 6 (rad), `object` 3 x 5
  (each item's position, sin and cos of its yaw; privileged state, as the robosuite tasks'
  object-state), `task` 3 (the target's one-hot). With an `image_shape` (the `_rgb` variants):
  `object` is left out and `image` (3, H, W), the wrist camera's RGB in [0, 1] (tasks/twin/camera.py),
  comes last: the keys and order of the real arm's rgb observation (tasks/mycobot/env.py).
- Items: three 25 mm cubes (red, green, blue) on three marks shuffled per episode, jittered by
  up to 8 mm and turned by up to 30 deg; the seed also draws the target.
- Stages: 0 reach; 1 grasp (both finger pads touch the target); 2 rotate (grasped, lifted 40 mm,
  turned 30 deg from its start). Success: stage 2 for 10 consecutive steps (the dwell).
- Reward: 1 on success steps, else stage / 3.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from tasks.twin.model import FINGER_OPEN, build_mjcf

STEP_M = 0.010
STEP_RAD = np.radians(5.0)
CONTROL_SUBSTEPS = 50
IK_ITERATIONS = 8
IK_DAMPING = 1e-4
BOX = np.array([[0.08, 0.24], [-0.14, 0.14], [0.010, 0.13]])  # workspace box of the grip site (m)
HOME_POS = np.array([0.15, 0.0, 0.10])
HOME_JOINTS_DEG = np.array([-25.0, 27.0, 37.0, 116.0, 0.0, 0.0])
ITEMS = (("red", (0.85, 0.1, 0.1, 1.0)), ("green", (0.1, 0.75, 0.1, 1.0)), ("blue", (0.1, 0.2, 0.85, 1.0)))
HALF = 0.0125
MARKS = np.array([[0.15, -0.06], [0.16, 0.0], [0.15, 0.06]])
JITTER_M = 0.008
JITTER_YAW = np.radians(30.0)
LIFT_M = 0.04
TURN_RAD = np.radians(30.0)
DWELL_STEPS = 10
ACTION_DIM = 7


def rotation(axis_angles: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, axis_angles / (np.linalg.norm(axis_angles) or 1.0), float(np.linalg.norm(axis_angles)))
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """The rotation vector taking `current` to `target` (world frame)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (target @ current.T).reshape(-1))
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


def yaw_of(quat_wxyz: np.ndarray) -> float:
    w, x, y, z = quat_wxyz
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class TwinArmEnv(gym.Env):
    """The arm, its IK tracking, physics stepping and observation; a task subclass places its
    items (`_place_items`), observes its goal (`task_obs`) and labels stages and success."""

    metadata: dict[str, Any] = {"render_modes": []}
    stage_names: tuple[str, ...] = ()
    items: tuple[tuple[str, tuple[float, float, float, float]], ...] = ITEMS
    task_obs_size = 0
    scene_xml = ""

    def __init__(self, horizon: int, image_shape: tuple[int, int, int] | None = None) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        self.horizon = int(horizon)
        self.model = mujoco.MjModel.from_xml_string(build_mjcf([(name, rgba, HALF) for name, rgba in self.items], self.scene_xml))
        self.data = mujoco.MjData(self.model)
        self._ik = mujoco.MjData(self.model)
        self.site = self.model.site("grip").id
        self.item_bodies = [self.model.body(name).id for name, _ in self.items]
        self.item_qpos = [self.model.jnt_qposadr[self.model.joint(f"{name}_free").id] for name, _ in self.items]
        self.pads = (self.model.geom("pad_left").id, self.model.geom("pad_right").id)
        self.item_geoms = [self.model.geom(name).id for name, _ in self.items]
        self.limits = self.model.jnt_range[:6]
        self.image_shape = None if image_shape is None else tuple(int(x) for x in image_shape)
        if self.image_shape is None:
            self.obs_keys: tuple[str, ...] = ("ee_pos", "ee_rot", "gripper", "joint_angles", "object", "task")
            self.obs_key_sizes: tuple[int, ...] = (3, 6, 1, 6, 5 * len(self.items), self.task_obs_size)
            self.image_offset: int | None = None
        else:
            self.obs_keys = ("ee_pos", "ee_rot", "gripper", "joint_angles", "task", "image")
            self.obs_key_sizes = (3, 6, 1, 6, self.task_obs_size, int(np.prod(self.image_shape)))
            self.image_offset = sum(self.obs_key_sizes[:-1])
        self._camera: Any = None  # made at the first observation (in the process that steps the env)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(sum(self.obs_key_sizes),), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self.home_joints = self._solve(HOME_POS, self._home_rotation(), np.radians(HOME_JOINTS_DEG), iterations=200)
        self.target_index = 0
        self._t = 0
        self._dwell = 0
        self.target_pos = HOME_POS.copy()
        self.target_rot = np.eye(3)
        self.joint_command = self.home_joints.copy()

    # -- kinematics ------------------------------------------------------------------------------

    def _home_rotation(self) -> np.ndarray:
        self._ik.qpos[:6] = np.radians(HOME_JOINTS_DEG)
        mujoco.mj_kinematics(self.model, self._ik)
        down = self._ik.site_xmat[self.site].reshape(3, 3).copy()
        # straighten it to exactly tool-down, keeping its yaw
        yaw = np.arctan2(down[1, 0], down[0, 0])
        return rotation(np.array([0.0, 0.0, yaw])) @ np.diag([1.0, -1.0, -1.0])

    def _solve(self, pos: np.ndarray, rot: np.ndarray, q: np.ndarray, iterations: int = IK_ITERATIONS) -> np.ndarray:
        q = q.copy()
        jacp = np.zeros((3, self.model.nv))
        jacr = np.zeros((3, self.model.nv))
        for _ in range(iterations):
            self._ik.qpos[:6] = q
            mujoco.mj_kinematics(self.model, self._ik)
            mujoco.mj_comPos(self.model, self._ik)
            error = np.concatenate([pos - self._ik.site_xpos[self.site], 0.3 * rotation_error(rot, self._ik.site_xmat[self.site].reshape(3, 3))])
            mujoco.mj_jacSite(self.model, self._ik, jacp, jacr, self.site)
            jac = np.vstack([jacp[:, :6], 0.3 * jacr[:, :6]])
            dq = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING * np.eye(6), error)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self.limits[:, 0], self.limits[:, 1])
        return q

    # -- gymnasium API -----------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:6] = self.home_joints
        self.data.qpos[6:8] = FINGER_OPEN
        self._place_items(rng)
        self.joint_command = self.home_joints.copy()
        self.data.ctrl[:6] = self.home_joints
        self.data.ctrl[6:8] = FINGER_OPEN
        mujoco.mj_forward(self.model, self.data)
        for _ in range(100):  # let the cubes settle
            mujoco.mj_step(self.model, self.data)
        self.target_pos = self.data.site_xpos[self.site].copy()
        self.target_rot = self.data.site_xmat[self.site].reshape(3, 3).copy()
        self._episode_start()
        self._t = self._dwell = 0
        return self._obs(), {"success": False, "stage": self.stage()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(ACTION_DIM), -1.0, 1.0)
        current = self.data.site_xpos[self.site]
        # the commanded target moves by the capped delta, stays in the box and within 3 cm of the
        # grip site (no wind-up against a blocked arm)
        self.target_pos = np.clip(self.target_pos + a[:3] * STEP_M, BOX[:, 0], BOX[:, 1])
        self.target_pos = current + np.clip(self.target_pos - current, -0.03, 0.03)
        self.target_rot = rotation(a[3:6] * STEP_RAD) @ self.target_rot
        self.joint_command = self._solve(self.target_pos, self.target_rot, self.joint_command)
        self.data.ctrl[:6] = self.joint_command
        self.data.ctrl[6:8] = FINGER_OPEN * (1.0 - (a[6] + 1.0) / 2.0)
        for _ in range(CONTROL_SUBSTEPS):
            mujoco.mj_step(self.model, self.data)
        self._t += 1
        stage = self.stage()
        success = self.success(stage)
        reward = 1.0 if success else stage / len(self.stage_names)
        return self._obs(), float(reward), False, self._t >= self.horizon, {"success": bool(success), "stage": int(stage)}

    # -- privileged state (stages, experts) ------------------------------------------------------------

    def item_pos(self, item: int) -> np.ndarray:
        return self.data.xpos[self.item_bodies[item]].copy()

    def item_yaw(self, item: int) -> float:
        return yaw_of(self.data.xquat[self.item_bodies[item]])

    def grip_pos(self) -> np.ndarray:
        return self.data.site_xpos[self.site].copy()

    def grip_yaw(self) -> float:
        mat = self.data.site_xmat[self.site].reshape(3, 3)
        return float(np.arctan2(mat[1, 0], mat[0, 0]))

    def finger_opening(self) -> float:
        return float(self.data.qpos[6] + self.data.qpos[7])

    def grasped(self, item: int) -> bool:
        touching = set()
        for contact in self.data.contact[: self.data.ncon]:
            pair = {int(contact.geom1), int(contact.geom2)}
            if self.item_geoms[item] in pair:
                touching |= pair & set(self.pads)
        return len(touching) == 2

    def place_item(self, item: int, xy: np.ndarray, yaw: float) -> None:
        adr = self.item_qpos[item]
        self.data.qpos[adr : adr + 7] = [xy[0], xy[1], HALF, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]

    def _place_items(self, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def _episode_start(self) -> None:
        """After the items settled: remember what the stage rule compares against."""

    def task_obs(self) -> np.ndarray:
        return np.zeros(0)

    def next_item(self) -> int:
        """The cube the scripted expert handles now (privileged)."""
        return self.target_index

    def next_spot(self) -> tuple[np.ndarray, float | None]:
        """Where the expert puts the cube it carries: the centre (m) and yaw (None: any)."""
        raise NotImplementedError

    def stage(self) -> int:
        raise NotImplementedError

    def success(self, stage: int) -> bool:
        raise NotImplementedError

    def get_state(self) -> np.ndarray:
        return np.concatenate([[self.data.time], self.data.qpos, self.data.qvel, self.joint_command, self.data.ctrl[6:8]])

    def _obs(self) -> np.ndarray:
        mat = self.data.site_xmat[self.site].reshape(3, 3)
        euler = np.array([np.arctan2(mat[2, 1], mat[2, 2]), np.arcsin(-np.clip(mat[2, 0], -1, 1)), np.arctan2(mat[1, 0], mat[0, 0])])
        parts = [self.grip_pos(), np.sin(euler), np.cos(euler), [self.finger_opening() / (2 * FINGER_OPEN)], self.data.qpos[:6]]
        if self.image_shape is None:
            objects = []
            for item in range(len(self.items)):
                yaw = self.item_yaw(item)
                objects += [*self.item_pos(item), np.sin(yaw), np.cos(yaw)]
            return np.concatenate([*parts, objects, self.task_obs()]).astype(np.float32)
        if self._camera is None:
            from tasks.twin.camera import WristCamera

            self._camera = WristCamera(self.model, self.image_shape)
        return np.concatenate([*parts, self.task_obs(), self._camera.frame(self.data).reshape(-1)]).astype(np.float32)

    def close(self) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = None


class TwinTargetGraspEnv(TwinArmEnv):
    """Target Grasp: grasp the observed target among two distractors, lift, turn and hold it."""

    stage_names = ("reach", "grasp", "rotate")
    task_obs_size = len(ITEMS)

    def _place_items(self, rng: np.random.Generator) -> None:
        for item, mark in enumerate(rng.permutation(len(ITEMS))):
            self.place_item(item, MARKS[mark] + rng.uniform(-JITTER_M, JITTER_M, size=2), rng.uniform(-JITTER_YAW, JITTER_YAW))
        self.target_index = int(rng.integers(len(ITEMS)))

    def _episode_start(self) -> None:
        self._start_yaw = self.item_yaw(self.target_index)
        self._rest_z = float(self.item_pos(self.target_index)[2])

    def task_obs(self) -> np.ndarray:
        return np.eye(len(ITEMS))[self.target_index]

    def stage(self) -> int:
        target = self.target_index
        if not self.grasped(target):
            return 0
        lifted = self.item_pos(target)[2] >= self._rest_z + LIFT_M
        turned = abs((self.item_yaw(target) - self._start_yaw + np.pi) % (2 * np.pi) - np.pi) >= TURN_RAD
        return 2 if lifted and turned else 1

    def success(self, stage: int) -> bool:
        self._dwell = self._dwell + 1 if stage == 2 else 0
        return self._dwell >= DWELL_STEPS


SHELF_XY = np.array([0.14, 0.07])
SHELF_HALF = np.array([0.035, 0.03, 0.0225])  # top at z = 0.045: 4.5 cm above the table
SHELF_TOP = 2 * SHELF_HALF[2]
SPOT_JITTER_M = 0.008
PLACE_TOLERANCE_M = 0.015
PLACE_TOLERANCE_RAD = np.radians(10.0)
OBJECT_MARK = np.array([0.15, -0.06])


class TwinHighShelfEnv(TwinArmEnv):
    """High-Shelf Placement: grasp the cube from the table and place it on the shelf (4.5 cm up) at
    the observed spot, within 15 mm (xy) and 10 deg (yaw, modulo 90) of the spot's pose, resting on
    the shelf with the fingers off it."""

    stage_names = ("reach", "grasp", "transport", "place")
    items = (("object", (0.85, 0.1, 0.1, 1.0)),)
    task_obs_size = 5  # the spot on the shelf: x, y, z of the cube's centre, sin and cos of its yaw
    scene_xml = (
        f'    <geom name="shelf" type="box" size="{SHELF_HALF[0]} {SHELF_HALF[1]} {SHELF_HALF[2]}" '
        f'pos="{SHELF_XY[0]} {SHELF_XY[1]} {SHELF_HALF[2]}" rgba="0.45 0.35 0.25 1" friction="1.0 0.005 0.0001"/>'
    )

    def _place_items(self, rng: np.random.Generator) -> None:
        self.place_item(0, OBJECT_MARK + rng.uniform(-JITTER_M, JITTER_M, size=2), rng.uniform(-JITTER_YAW, JITTER_YAW))
        self.spot = np.array([*(SHELF_XY + rng.uniform(-SPOT_JITTER_M, SPOT_JITTER_M, size=2)), SHELF_TOP + HALF])
        self.spot_yaw = float(rng.uniform(-JITTER_YAW, JITTER_YAW))

    def task_obs(self) -> np.ndarray:
        return np.array([*self.spot, np.sin(self.spot_yaw), np.cos(self.spot_yaw)])

    def next_spot(self) -> tuple[np.ndarray, float | None]:
        return self.spot, self.spot_yaw

    def placed(self) -> bool:
        pos = self.item_pos(0)
        yaw_error = abs((self.item_yaw(0) - self.spot_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)
        resting = abs(pos[2] - self.spot[2]) <= 0.004
        return resting and float(np.linalg.norm(pos[:2] - self.spot[:2])) <= PLACE_TOLERANCE_M and yaw_error <= PLACE_TOLERANCE_RAD

    def touched(self) -> bool:
        return any(self.item_geoms[0] in (int(c.geom1), int(c.geom2)) and {int(c.geom1), int(c.geom2)} & set(self.pads) for c in self.data.contact[: self.data.ncon])

    def stage(self) -> int:
        if self.grasped(0):
            return 2 if self.item_pos(0)[2] - HALF >= SHELF_TOP + 0.005 else 1
        return 3 if self.placed() and not self.touched() else 0

    def success(self, stage: int) -> bool:
        return stage == 3


STACK_TOLERANCE_M = 0.012


class TwinStackingEnv(TwinArmEnv):
    """Stacking: three cubes on shuffled marks (jittered as Target Grasp's); stack green on blue,
    then red on green. A cube is stacked when it rests on the one below (centres within 12 mm in
    xy, 2 half-sizes apart in height, not grasped). `task` observes the three flags "blue is the
    base, green stacked, red stacked" as 0/1. Stages: reach, grasp (green), stack_one (green
    stacked), grasp_second (green stacked, red grasped), stacked (both stacked, no finger pad
    touching red) = success."""

    stage_names = ("reach", "grasp", "stack_one", "grasp_second", "stacked")
    items = (("blue", (0.1, 0.2, 0.85, 1.0)), ("green", (0.1, 0.75, 0.1, 1.0)), ("red", (0.85, 0.1, 0.1, 1.0)))
    task_obs_size = 3

    def _place_items(self, rng: np.random.Generator) -> None:
        for item, mark in enumerate(rng.permutation(len(self.items))):
            self.place_item(item, MARKS[mark] + rng.uniform(-JITTER_M, JITTER_M, size=2), rng.uniform(-JITTER_YAW, JITTER_YAW))

    def on(self, upper: int, lower: int) -> bool:
        a, b = self.item_pos(upper), self.item_pos(lower)
        return float(np.linalg.norm(a[:2] - b[:2])) <= STACK_TOLERANCE_M and abs(a[2] - b[2] - 2 * HALF) <= 0.004 and not self.grasped(upper)

    def stacked_count(self) -> int:
        if not self.on(1, 0):
            return 0
        return 2 if self.on(2, 1) else 1

    def task_obs(self) -> np.ndarray:
        count = self.stacked_count()
        return np.array([1.0, float(count >= 1), float(count >= 2)])

    def next_item(self) -> int:
        return 1 if self.stacked_count() == 0 else 2

    def next_spot(self) -> tuple[np.ndarray, float | None]:
        below = self.next_item() - 1
        return self.item_pos(below) + np.array([0.0, 0.0, 2 * HALF]), None  # any yaw stacks

    def stage(self) -> int:
        count = self.stacked_count()
        if count == 2:
            touched = any(self.item_geoms[2] in (int(c.geom1), int(c.geom2)) and {int(c.geom1), int(c.geom2)} & set(self.pads) for c in self.data.contact[: self.data.ncon])
            return 3 if touched else 4
        if count == 1:
            return 3 if self.grasped(2) else 2
        return 1 if self.grasped(1) else 0

    def success(self, stage: int) -> bool:
        return stage == 4
