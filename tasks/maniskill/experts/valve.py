"""RotateValve expert (D'Claw hand, `pd_joint_delta_pos`): push the valve's spokes round with
the three fingertips in synchronised strokes until ManiSkill's success (RotateValveLevel0-v1:
the tri-valve turned by pi/2 in the commanded direction).

Geometry (ManiSkill 3.0.1). The hand hangs upside down above the valve. Each finger has a root
joint that swings it sideways and two parallel joints that bend it in its own plane. The
valve's spokes are capsules (radius 1.95 cm, 6.2 cm long) lying flat at z = 7 cm; a positive
valve angle (the commanded direction on levels 0-3) turns them clockwise seen from above.
Angles below are round the valve's axis, relative to each finger's *home angle* (where its tip
points at ManiSkill's reset posture). At push height a fingertip reaches -150 to +30 degrees of
that 5 cm from the axis; it cannot lift clear over the spokes in the middle of that arc, so it
goes round the spokes' outer ends (9.4 cm from the axis) instead.

Every finger is kept "elbow out" (middle joint outside, last link reaching back in to the
valve): elbow in, the three middle links meet above the valve's axis and jam each other half-way
through a stroke. Elbow out, the last link leans clockwise, so a finger landing counter-clockwise
of its home angle presses down on top of the spoke it is about to push and jams it: landings
are kept within [-120, 0] degrees.

One cycle, each finger on its own spoke, re-decided every step from the privileged state (joint
positions, valve pose):

- **reposition**: travel round the axis to the landing point beside a spoke (its
  counter-clockwise side: centre line + capsule radius + tip radius, 5 cm from the axis): along
  the gap between two spokes, out round the end of any spoke in the way, and in again;
- **push**: clockwise, by a Jacobian-transpose force along the circle's tangent while a position
  servo holds the radius and the height, until the finger's reach ends (-150 degrees) or the
  push stalls;
- **wait**: hold still until all three fingers have finished; then the next cycle starts.

All three fingers land in the same spoke phase (a circular mean over the three-fold symmetry),
so a stroke turns the valve by 30-150 degrees: about a third of the episodes need one stroke
(success after 51-61 steps), the others a second one (99-124 steps). Synchronised cycles keep the
fingers apart: the end of one finger's stroke is where the next finger lands, and they are
never there at once. A perturbed or stopped finger re-enters the gait from wherever it is (a
finger knocked off its push line waits for the next cycle; the reposition path starts from any
position, and a finger flipped to elbow-in is driven back).

Cartesian fingertip targets become joint deltas through the D'Claw's kinematic model (pinocchio,
from ManiSkill's articulation) and a damped least-squares step, scaled so that no joint is asked
for more than the controller's 0.1 rad per step (the PD drive then moves it ~0.04 rad).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from tasks.maniskill.experts.motion import quat_wxyz_to_matrix, to_numpy

HOME_QPOS = np.array([0.7, -0.7, -0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # ManiSkill's reset posture (roots of f1, f2, f3, middle joints, last joints)
ELBOW_OUT = np.array([1.0, -1.0, 1.0])  # sign of each finger's last joint (indices 6, 7, 8) elbow out (the fingers' joint axes differ)
BRANCH_MIN = 0.15  # rad: the last joint stays at least this far on the elbow-out side
JOINT_STEP = 0.1  # rad per unit action (pd_joint_delta_pos)
SHADOW = 0.0195 + 0.0125  # capsule radius + fingertip radius and margin (m): how close the tip's centre line may pass a spoke's
SPOKE_END = 0.088  # beyond this distance (m) from the axis the tip passes the spokes' ends (6.2 + 1.95 cm + tip)
PUSH_R = 0.05  # fingertip distance (m) from the valve axis while pushing
OUT_R = 0.094  # distance (m) from the axis at which a repositioning finger goes round a spoke's end
PUSH_Z = 0.076  # fingertip height (m) while pushing (spokes span 5.05-8.95 cm)
MOVE_Z = 0.08  # fingertip height (m) while repositioning (an elbow-out finger reaches further out higher up)
LAND_MAX = 0.0  # the most counter-clockwise landing angle (rel. home); beyond it the finger jams the spoke (see above)
PUSH_END = np.radians(150)  # the most clockwise push angle (rel. home, i.e. -150 degrees)
LANDED = np.radians(8)  # angular distance to the landing point at which the push starts
STALL_FROM = np.radians(100)  # beyond -100 degrees a finger that stops advancing has reached its end (before it: jammed, 3x longer)
STALL_STEPS = 6
STALL_ADVANCE = np.radians(2.0)  # angular advance over STALL_STEPS below which the push has stalled
GIVE_UP_STEPS = 70  # a finger that has not landed after this many steps waits for the next cycle
ANGLE_STEP = 0.3  # rad: how far round the axis one repositioning target lies
MAX_STEP = 0.03  # m: Cartesian target distance per step while moving freely
POS_GAIN = 3.0
PUSH_FORCE = 1.5  # Jacobian-transpose gain of the tangential push
DAMPING = 1e-4


def wrap(angle: Any) -> Any:
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


class HandModel:
    """Forward kinematics and fingertip Jacobians of the D'Claw (world frame, batch of one env)."""

    def __init__(self, ms: Any) -> None:
        robot = ms.agent.robot
        self.model = robot.create_pinocchio_model()
        names = [link.name for link in robot.get_links()]
        self.tips = [names.index(link.name) for link in ms.agent.tip_links]
        raw = to_numpy(robot.pose.raw_pose).reshape(-1, 7)[0]
        self.base_pos, self.base_rot = raw[:3], quat_wxyz_to_matrix(raw[3:])
        limits = to_numpy(robot.get_qlimits()).reshape(-1, 9, 2)[0]
        self.lower, self.upper = limits[:, 0].copy(), limits[:, 1].copy()
        for f, sign in enumerate(ELBOW_OUT):  # the elbow-out branch as a joint limit of the last joints
            if sign > 0:
                self.lower[6 + f] = BRANCH_MIN
            else:
                self.upper[6 + f] = -BRANCH_MIN

    def tips_at(self, qpos: np.ndarray) -> np.ndarray:
        """(3, 3): fingertip positions for joint positions `qpos`."""
        self.model.compute_forward_kinematics(qpos)
        return np.array([self.base_pos + self.base_rot @ np.asarray(self.model.get_link_pose(i).p) for i in self.tips])

    def jacobians(self, qpos: np.ndarray, eps: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
        """Tip positions (3, 3) and per-finger Jacobians (finger, xyz, its 3 joints). Finger f's
        joints are f, f+3, f+6; the fingers are independent, so one perturbation per joint
        level serves all three."""
        tips = self.tips_at(qpos)
        jac = np.zeros((3, 3, 3))
        for k in range(3):
            dq = qpos.copy()
            dq[3 * k : 3 * k + 3] += eps
            jac[:, :, k] = (self.tips_at(dq) - tips) / eps
        return tips, jac


def spoke_offsets(ms: Any) -> np.ndarray:
    """Angles of the valve's spokes in the valve link's frame (from its capsule collision shapes;
    `_objs[0]` is the SAPIEN link behind ManiSkill's batch-of-one `Link`)."""
    link = ms.valve_link._objs[0]
    return np.array([np.arctan2(s.local_pose.p[1], s.local_pose.p[0]) for s in link.get_collision_shapes()])


def valve_yaw(ms: Any) -> float:
    rot = quat_wxyz_to_matrix(to_numpy(ms.valve_link.pose.q).reshape(-1, 4)[0])
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def shadow(radius: float) -> float:
    """Half-angle round the axis that a spoke blocks for a fingertip at `radius`."""
    return float(np.arcsin(min(SHADOW / max(radius, 1e-6), 1.0)))


def common_phase(landings: np.ndarray, home: np.ndarray) -> float:
    """The landing angle (rel. home) all three fingers use, in [LAND_MAX - 120 deg, LAND_MAX].

    Each finger has one landing point per spoke spacing, at nearly the same angle relative to
    its home (the valve sits up to 2 cm off the hand's axis); the circular mean over the
    n-fold symmetry of those angles gives every finger the same spoke phase."""
    n = len(landings)
    rel = (landings[None, :] - home[:, None]).ravel()
    mean = float(np.angle(np.exp(1j * n * rel).sum())) / n
    period = 2 * np.pi / n
    while mean > LAND_MAX:
        mean -= period
    while mean < LAND_MAX - period:
        mean += period
    return mean


@dataclass
class ValveExpert:
    """Per-finger gait modes ("reposition", "push", "wait"), steps spent in them and, while pushing,
    the finger's recent angles (stall detection); everything else is re-read every step."""

    modes: list[str] = field(default_factory=lambda: ["reposition"] * 3)
    steps_in_mode: list[int] = field(default_factory=lambda: [0, 0, 0])
    history: list[list[float]] = field(default_factory=lambda: [[], [], []])
    _model: HandModel | None = None
    _model_of: int | None = None
    _spokes: np.ndarray | None = None

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        ms = env.unwrapped.ms
        if float(to_numpy(ms.rotate_direction).reshape(-1)[0]) < 0:
            raise NotImplementedError("ValveExpert turns valves clockwise only (RotateValve levels 0-3)")
        if self._model is None or self._model_of != id(ms):
            self._model, self._model_of = HandModel(ms), id(ms)
        self._spokes = spoke_offsets(ms)
        self.modes = ["reposition"] * 3
        self.steps_in_mode = [0, 0, 0]
        self.history = [[], [], []]

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        ms = env.unwrapped.ms
        if self._model is None or self._spokes is None:
            self.reset(env, np.random.default_rng(0))
        model = self._model
        qpos = to_numpy(ms.agent.robot.get_qpos()).reshape(-1)[:9]
        tips, jac = model.jacobians(qpos)
        centre = to_numpy(ms.valve_link.pose.p).reshape(-1)[:3]
        home_tips = model.tips_at(HOME_QPOS)
        home = np.arctan2(home_tips[:, 1] - centre[1], home_tips[:, 0] - centre[0])
        spokes = valve_yaw(ms) + self._spokes
        landings = spokes + shadow(PUSH_R)
        if all(mode == "wait" for mode in self.modes):  # every finger has finished its stroke: next cycle
            self.modes, self.steps_in_mode = ["reposition"] * 3, [0, 0, 0]
        phase = common_phase(landings, home)
        dq = np.zeros(9)
        for f in range(3):
            land = float(landings[int(np.argmin(np.abs(wrap(landings - home[f] - phase))))])
            target, push = self._finger_target(f, tips[f], centre, float(home[f]), land, spokes)
            joints = [f, f + 3, f + 6]
            dq[joints] = self._joint_step(joints, qpos[joints], tips[f], jac[f], target, push, centre)
        return np.clip(dq / JOINT_STEP, -1.0, 1.0).astype(np.float32)

    def _finger_target(self, f: int, tip: np.ndarray, centre: np.ndarray, home: float, land: float, spokes: np.ndarray) -> tuple[np.ndarray, bool]:
        """This finger's Cartesian target and whether it is pushing; advances its mode."""
        rel_xy = tip[:2] - centre[:2]
        r, ang, z = float(np.linalg.norm(rel_xy)), float(np.arctan2(rel_xy[1], rel_xy[0])), float(tip[2])

        def point(radius: float, angle: float, height: float) -> np.ndarray:
            return np.array([centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle), height])

        mode = self.modes[f]
        self.steps_in_mode[f] += 1
        if mode == "push":
            hist = self.history[f]
            hist.append(ang)
            window = STALL_STEPS if wrap(ang - home) < -STALL_FROM else 3 * STALL_STEPS  # near its reach's end, or jammed
            stalled = len(hist) > window and wrap(hist[-1 - window] - ang) < STALL_ADVANCE
            lost = r > PUSH_R + 0.03 or abs(z - PUSH_Z) > 0.02
            if wrap(ang - home) < -PUSH_END or stalled or lost:
                mode = "wait"
        elif mode == "reposition":
            if abs(wrap(ang - land)) < LANDED and r < PUSH_R + 0.012 and abs(z - PUSH_Z) < 0.012:
                mode, self.history[f] = "push", []
            elif self.steps_in_mode[f] > GIVE_UP_STEPS or not -PUSH_END <= wrap(land - home) <= LAND_MAX + np.radians(10):
                mode = "wait"  # cannot land this cycle
        if mode != self.modes[f]:
            self.modes[f], self.steps_in_mode[f] = mode, 0
        if mode == "wait":
            return tip.copy(), False
        if mode == "push":
            return point(PUSH_R, ang, PUSH_Z), True
        return self._reposition(r, ang, z, land, spokes, point), False

    @staticmethod
    def _reposition(r: float, ang: float, z: float, land: float, spokes: np.ndarray, point: Callable[[float, float, float], np.ndarray]) -> np.ndarray:
        """Next target on the way round the axis to the landing point, out past the end of any
        spoke in the way (a spoke is radial: moving radially never crosses one)."""
        travel = float(wrap(land - ang))
        direction = 1.0 if travel >= 0 else -1.0
        ahead = wrap((spokes - ang) * direction)  # angular distance to each spoke along the travel
        if r < SPOKE_END:  # spokes ahead (the one just pushed, right behind, is not in the way)
            in_the_way = [a for a in ahead if 0.0 < a < abs(travel)]
        else:  # outside: a spoke just passed is in the way of going in until well behind
            in_the_way = [a for a in ahead if -shadow(0.07) - np.radians(3) < a < abs(travel)]
        if not in_the_way:  # round and in to the landing point
            step = float(np.clip(travel, -ANGLE_STEP, ANGLE_STEP))
            return point(PUSH_R, ang + step, MOVE_Z if abs(travel) > LANDED else PUSH_Z)
        if r >= SPOKE_END:  # round the outside of the spoke ends
            return point(OUT_R, ang + direction * ANGLE_STEP, MOVE_Z)
        # inside, with a spoke ahead: along the gap towards it and out, keeping clear of its flank
        # (going straight out far from the spoke would stretch the finger to its reach)
        clear = min(in_the_way) - shadow(r) - np.radians(6)
        if clear > np.radians(20):
            return point(r, ang + direction * min(clear - np.radians(15), ANGLE_STEP), MOVE_Z)
        step = float(np.clip(clear, 0.0, ANGLE_STEP))
        return point(min(r + 0.03, OUT_R), ang + direction * step, float(np.clip(z, MOVE_Z, 0.1)))

    def _joint_step(self, joints: list[int], q: np.ndarray, tip: np.ndarray, jac: np.ndarray, target: np.ndarray, push: bool, centre: np.ndarray) -> np.ndarray:
        """Joint deltas of one finger towards `target`: damped least squares, joints at their
        limits (the elbow-out branch included) frozen; while pushing, plus a Jacobian-transpose
        force along the clockwise tangent."""
        model = self._model
        lower, upper = model.lower[joints], model.upper[joints]
        err = target - tip
        if not push:
            dist = float(np.linalg.norm(err))
            if dist > MAX_STEP:
                err = err * MAX_STEP / dist
        j = jac.copy()
        for _ in range(3):
            step = j.T @ np.linalg.solve(j @ j.T + DAMPING * np.eye(3), err)
            blocked = ((q + step < lower + 0.02) & (step < 0)) | ((q + step > upper - 0.02) & (step > 0))
            if not blocked.any():
                break
            j[:, blocked] = 0.0
        step = POS_GAIN * step
        if push:
            ang = np.arctan2(tip[1] - centre[1], tip[0] - centre[0])
            step = step + PUSH_FORCE * (jac.T @ np.array([np.sin(ang), -np.cos(ang), 0.0]))
        # back onto the elbow-out side (the reset posture is straight; a perturbation may flip a finger)
        step = step + np.clip(lower - q, 0.0, None) - np.clip(q - upper, 0.0, None)
        biggest = float(np.abs(step).max())
        if biggest > JOINT_STEP:
            step = step * JOINT_STEP / biggest
        return step
