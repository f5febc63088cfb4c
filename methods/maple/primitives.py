"""MAPLE's primitive library as closed loops of low-level actions on the task's own env.

Every primitive is started from the current flat observation with its parameters in [-1, 1]
(clipped there first) and then asked for one low-level action per env step (`next_action(obs)`),
until it returns None: it has reached its last waypoint, or used its step cap. The loops read
only the flat observation (`PrimitiveView`'s end-effector slices), so the same code runs in
training and inside the harness's evaluator.

Parameters -> low-level deltas. Positions are absolute: p in [-1, 1] maps linearly into the
task's workspace box (`low + (p + 1) / 2 * (high - low)`). At each step the loop commands the
translation `(waypoint - eef) / pos_scale` (the OSC controller's goal is current pose + delta),
times POS_GAIN, its norm capped at 1 action unit (the direction of travel is kept), until the grip site is
within `REACHED` of the waypoint. Orientation: the gripper is held pointing down; the rotation
command is the axis-angle of `Rz(yaw) @ down_rotation @ R_eef^T` over `rot_scale`, where the
target yaw is p * pi/2 taken modulo pi nearest the current yaw (a parallel gripper is
symmetric under half a turn, and this keeps the wrist away from its joint limits).

| primitive | parameters | loop | cap |
|---|---|---|---|
| atomic | d pos, d yaw, gripper | one low-level step: translation p (action units), yaw p * rot_scale rad | 1 |
| reach | pos | rise to max(eef z, target z), move in xy, descend; the gripper keeps its state | 30 |
| grasp | pos, yaw | open, reach (turning to yaw) to within 1 cm, close for CLOSE_STEPS | 40 |
| push | start pos, yaw, delta | close, reach start, move by delta * PUSH_RANGE (clipped to the box) | 40 |
| release | - | open the gripper for RELEASE_STEPS, holding position | 5 |

The caps are twice MAPLE's (15 / 20 / 20): under this project's OSC_POSE at 20 Hz a full
command moves the grip site about 1.3 cm a step (measured on lift), so a 15-step reach could not
cross the workspace. Every step still counts against the budget (methods/README.md, "MAPLE").

A task without rotation or gripper in its view (the toy task) drops those parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from harness.primitive_view import PrimitiveView

PRIMITIVES: tuple[str, ...] = ("atomic", "reach", "grasp", "push", "release")
MAX_STEPS = {"atomic": 1, "reach": 30, "grasp": 40, "push": 40, "release": 5}
REACHED = 0.02  # metres: a waypoint is reached within this distance
VIA_REACHED = 0.03  # looser for the intermediate waypoints (rise, travel)
GRASP_REACHED = 0.01  # grasp closes only this close to its target (or when its reserve is reached)
CLOSE_STEPS = 5  # grasp: steps closing the fingers at the target
RELEASE_STEPS = 5
PUSH_RANGE = 0.15  # metres of push per unit of the delta parameter
POS_GAIN = 2.5  # translation command per unit of (error / pos_scale), before the norm cap
OPEN, CLOSE = -1.0, 1.0


def param_dims(view: PrimitiveView) -> dict[str, int]:
    """Parameters each primitive reads (the first d of the shared parameter vector)."""
    n, yaw, grip = view.pos_dim, int(view.has_yaw), int(view.has_gripper)
    return {"atomic": n + yaw + grip, "reach": n, "grasp": n + yaw, "push": 2 * n + yaw, "release": 0}


def to_workspace(view: PrimitiveView, p: np.ndarray) -> np.ndarray:
    """Parameters in [-1, 1] (clipped) -> a point of the workspace box."""
    p = np.clip(np.asarray(p, dtype=np.float64), -1.0, 1.0)
    return view.workspace_low + (p + 1.0) / 2.0 * (view.workspace_high - view.workspace_low)


def eef_rotation(view: PrimitiveView, obs: np.ndarray) -> np.ndarray:
    return Rotation.from_quat(np.asarray(obs[view.eef_quat], dtype=np.float64)).as_matrix()


def eef_yaw(view: PrimitiveView, obs: np.ndarray) -> float:
    """Yaw of the end effector about world z, relative to the view's down orientation."""
    m = eef_rotation(view, obs) @ view.down_rotation.T
    return float(np.arctan2(m[1, 0], m[0, 0]))


def nearest_half_turn(target: float, current: float) -> float:
    return current + float((target - current + np.pi / 2) % np.pi - np.pi / 2)


def servo(view: PrimitiveView, obs: np.ndarray, target: np.ndarray, yaw: float | None, gripper: float) -> np.ndarray:
    """One low-level action towards `target` (and the down orientation at `yaw`)."""
    action = np.zeros(view.act_dim, np.float64)
    move = POS_GAIN * (np.asarray(target) - obs[view.eef_pos]) / view.pos_scale
    norm = float(np.linalg.norm(move))
    action[view.pos_action] = move / norm if norm > 1.0 else move
    if view.has_yaw and yaw is not None:
        goal = Rotation.from_rotvec([0.0, 0.0, yaw]).as_matrix() @ view.down_rotation
        action[view.rot_action] = Rotation.from_matrix(goal @ eef_rotation(view, obs).T).as_rotvec() / view.rot_scale
    if view.has_gripper:
        action[view.gripper_action] = gripper
    return np.clip(action, -1.0, 1.0).astype(np.float32)


@dataclass
class Waypoint:
    target: np.ndarray | None  # None: hold the position where this waypoint starts
    gripper: float
    tolerance: float = REACHED
    hold: int = 0  # > 0: a fixed number of steps instead of a distance test


@dataclass
class PrimitiveRun:
    """One primitive being executed: waypoints, visited in order, within a step cap."""

    view: PrimitiveView
    name: str
    waypoints: list[Waypoint]
    yaw: float | None
    cap: int
    reserve: int = 0  # steps kept for the last waypoint (grasp's closing)
    steps: int = 0
    gripper: float = OPEN  # the last gripper command (carried to the next primitive)
    atomic: np.ndarray | None = None  # atomic: the single action
    _held: np.ndarray | None = field(default=None, repr=False)
    _held_for: int = 0

    def next_action(self, obs: np.ndarray) -> np.ndarray | None:
        if self.steps >= self.cap:
            return None
        if self.atomic is not None:
            self.steps += 1
            return self.atomic
        while self.waypoints:
            point = self.waypoints[0]
            movable = self.cap - self.steps > self.reserve or len(self.waypoints) == 1
            if point.hold:
                if self._held_for >= point.hold:
                    self._next()
                    continue
                if self._held is None:
                    self._held = np.array(obs[self.view.eef_pos], np.float64)
                self._held_for += 1
                return self._act(obs, self._held, point.gripper)
            pos = obs[self.view.eef_pos]
            if not movable or float(np.linalg.norm(point.target - pos)) < point.tolerance:
                self._next()
                continue
            return self._act(obs, point.target, point.gripper)
        if self.steps == 0:  # already there: every primitive spends at least one step, holding still
            return self._act(obs, np.array(obs[self.view.eef_pos], np.float64), self.gripper)
        return None

    def _next(self) -> None:
        self.waypoints.pop(0)
        self._held, self._held_for = None, 0

    def _act(self, obs: np.ndarray, target: np.ndarray, gripper: float) -> np.ndarray:
        self.steps += 1
        self.gripper = gripper
        return servo(self.view, obs, target, self.yaw, gripper)


class PrimitiveLibrary:
    """Starts primitives from parameters; `dims` gives each one's parameter count."""

    def __init__(self, view: PrimitiveView) -> None:
        self.view = view
        self.dims = param_dims(view)
        self.param_dim = max(self.dims.values())

    def masks(self) -> np.ndarray:
        """[K, P] 1 where primitive k reads parameter i."""
        out = np.zeros((len(PRIMITIVES), self.param_dim), np.float32)
        for k, name in enumerate(PRIMITIVES):
            out[k, : self.dims[name]] = 1.0
        return out

    def position(self, name: str, params: np.ndarray) -> np.ndarray | None:
        """The workspace point a primitive's affordance is judged at (None: atomic, release)."""
        if name in ("reach", "grasp", "push"):
            return to_workspace(self.view, params[: self.view.pos_dim])
        return None

    def start(self, name: str, params: np.ndarray, obs: np.ndarray, gripper: float) -> PrimitiveRun:
        view, n = self.view, self.view.pos_dim
        p = np.clip(np.asarray(params, np.float64), -1.0, 1.0)
        current_yaw = eef_yaw(view, obs) if view.has_yaw else None
        if name == "atomic":
            grip = float(p[n + int(view.has_yaw)]) if view.has_gripper else gripper
            action = np.zeros(view.act_dim, np.float64)
            action[view.pos_action] = p[:n]
            if view.has_yaw:
                goal_yaw = current_yaw + float(p[n]) * view.rot_scale
                action = servo(view, obs, obs[view.eef_pos] + p[:n] * view.pos_scale, goal_yaw, grip).astype(np.float64)
                action[view.pos_action] = p[:n]
            elif view.has_gripper:
                action[view.gripper_action] = grip
            return PrimitiveRun(view, name, [], None, 1, gripper=grip, atomic=np.clip(action, -1, 1).astype(np.float32))
        if name == "release":
            return PrimitiveRun(view, name, [Waypoint(None, OPEN, hold=RELEASE_STEPS)], current_yaw, MAX_STEPS[name], gripper=OPEN)
        target = to_workspace(view, p[:n])
        yaw = current_yaw
        if name in ("grasp", "push") and view.has_yaw:
            yaw = nearest_half_turn(float(p[n]) * np.pi / 2, current_yaw)
        grip = {"reach": gripper, "grasp": OPEN, "push": CLOSE}[name]
        waypoints = self._approach(obs, target, grip)
        reserve = 0
        if name == "grasp":
            waypoints[-1].tolerance = GRASP_REACHED
            waypoints.append(Waypoint(None, CLOSE, hold=CLOSE_STEPS))
            reserve = CLOSE_STEPS
        if name == "push":
            delta = p[n + int(view.has_yaw) : 2 * n + int(view.has_yaw)] * PUSH_RANGE
            end = np.clip(target + delta, view.workspace_low, view.workspace_high)
            waypoints.append(Waypoint(end, CLOSE))
        return PrimitiveRun(view, name, waypoints, yaw, MAX_STEPS[name], reserve=reserve, gripper=gripper)

    def _approach(self, obs: np.ndarray, target: np.ndarray, gripper: float) -> list[Waypoint]:
        """Rise to max(eef z, target z), move in xy, descend (3-D); straight there otherwise."""
        if self.view.pos_dim != 3:
            return [Waypoint(target, gripper)]
        pos = np.asarray(obs[self.view.eef_pos], np.float64)
        travel = max(float(pos[2]), float(target[2]))
        return [
            Waypoint(np.array([pos[0], pos[1], travel]), gripper, VIA_REACHED),
            Waypoint(np.array([target[0], target[1], travel]), gripper, VIA_REACHED),
            Waypoint(target, gripper),
        ]


def atomic_params(view: PrimitiveView, action: np.ndarray, param_dim: int) -> np.ndarray:
    """A logged low-level action as the atomic primitive's parameters (translation, the
    rotation about world z, gripper; the x/y rotation commands are dropped: atomic keeps the
    gripper pointing down), zero-padded to the shared parameter vector."""
    parts = [np.asarray(action[view.pos_action], np.float32)]
    if view.has_yaw:
        parts.append(np.asarray(action[view.rot_action], np.float32)[2:3])
    if view.has_gripper:
        parts.append(np.asarray(action[view.gripper_action : view.gripper_action + 1], np.float32))
    out = np.zeros(param_dim, np.float32)
    flat = np.concatenate(parts)
    out[: len(flat)] = flat
    return np.clip(out, -1.0, 1.0)
