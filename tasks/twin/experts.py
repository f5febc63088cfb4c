"""Scripted experts of the simulated twins (privileged state, closed-loop): Target Grasp, and
High-Shelf (`TwinHighShelfExpert`, the same pick, then a carry onto the shelf spot) and Stacking
(`TwinStackingExpert`: the High-Shelf expert with the next block and the top of the stack as spot).
Each asks the env for `next_item()` (the cube to handle) and, when carrying, `next_spot()`.

Target Grasp:

Top-down grasp of the target cube across two faces (the gripper's yaw matched to the cube's,
modulo 90 deg, the nearest): hover 5 cm above it while aligning, descend once within 4 mm and
4 deg, close at the grasp height, then lift 6 cm and turn the wrist 40 deg (the cube turns with
it) and hold. A close that shuts the fingers on nothing re-opens and re-tries from the hover.
The only memory is the close timer and the yaw at the grasp."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from tasks.twin.env import STEP_M, STEP_RAD, rotation, rotation_error

HOVER_M = 0.05
GRASP_DZ = 0.004  # grip site above the cube's centre at the grasp
ALIGN_M = 0.004
ALIGN_RAD = np.radians(4.0)
CLOSE_STEPS = 4
LIFT_M = 0.06
TURN_RAD = np.radians(40.0)


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


class TwinTargetGraspExpert:
    def __init__(self) -> None:
        self.closing = 0
        self.grasp_yaw: float | None = None

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.closing = 0
        self.grasp_yaw = None

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim = env.unwrapped
        target = sim.next_item()
        grip, grip_yaw = sim.grip_pos(), sim.grip_yaw()
        cube = sim.item_pos(target)
        if sim.grasped(target) and self.closing >= CLOSE_STEPS:
            if self.grasp_yaw is None:
                self.grasp_yaw = grip_yaw
            return self.carry(sim, grip, grip_yaw, cube)
        self.grasp_yaw = None
        return self.pick(sim, grip, grip_yaw, cube)

    def carry(self, sim, grip: np.ndarray, grip_yaw: float, cube: np.ndarray) -> np.ndarray:
        """Holding the cube: lift straight up and turn the wrist."""
        assert self.grasp_yaw is not None
        goal = np.array([grip[0], grip[1], sim._rest_z + LIFT_M + GRASP_DZ + 0.005])
        return self._servo(sim, grip, grip_yaw, goal, self.grasp_yaw + TURN_RAD, 1.0)

    def pick(self, sim, grip: np.ndarray, grip_yaw: float, cube: np.ndarray) -> np.ndarray:
        """Not holding it: align over the cube, descend, close (re-try when the fingers miss)."""
        target = sim.next_item()
        face_yaw = sim.item_yaw(target)
        yaw = face_yaw + np.pi / 2 * round(_wrap(grip_yaw - face_yaw) / (np.pi / 2))
        xy_error = float(np.linalg.norm(cube[:2] - grip[:2]))
        aligned = xy_error <= ALIGN_M and abs(_wrap(yaw - grip_yaw)) <= ALIGN_RAD
        grasp_z = cube[2] + GRASP_DZ
        if xy_error > 0.02 and grip[2] < cube[2] + HOVER_M - 0.01:
            # far from the cube and low (after a release, a slip, a knock): rise straight up first,
            # open, so the fingers do not sweep through the other cubes
            self.closing = 0
            return self._servo(sim, grip, grip_yaw, np.array([grip[0], grip[1], cube[2] + HOVER_M]), grip_yaw, -1.0)
        if self.closing > 0:
            self.closing += 1
            if self.closing > CLOSE_STEPS and not sim.grasped(target):
                self.closing = -6  # open again and re-try after a few steps
            return self._servo(sim, grip, grip_yaw, np.array([cube[0], cube[1], grasp_z]), yaw, 1.0)
        if self.closing < 0:
            self.closing += 1
            return self._servo(sim, grip, grip_yaw, np.array([cube[0], cube[1], cube[2] + HOVER_M]), yaw, -1.0)
        if aligned and abs(grip[2] - grasp_z) <= 0.003:
            self.closing = 1
            return self._servo(sim, grip, grip_yaw, np.array([cube[0], cube[1], grasp_z]), yaw, 1.0)
        # funnel: the allowed height above the grasp grows with the misalignment
        allowed = grasp_z + min(HOVER_M, 4.0 * max(0.0, xy_error - ALIGN_M) + 0.5 * max(0.0, abs(_wrap(yaw - grip_yaw)) - ALIGN_RAD))
        z = max(grasp_z, min(grip[2], allowed)) if grip[2] > allowed - 0.002 or aligned else allowed
        if not aligned:
            z = max(z, allowed)
        return self._servo(sim, grip, grip_yaw, np.array([cube[0], cube[1], z]), yaw, -1.0)

    @staticmethod
    def _servo(sim, grip: np.ndarray, grip_yaw: float, goal: np.ndarray, yaw: float, gripper: float) -> np.ndarray:
        action = np.zeros(7, dtype=np.float32)
        action[:3] = np.clip((goal - grip) / STEP_M, -1.0, 1.0)
        desired = rotation(np.array([0.0, 0.0, yaw])) @ np.diag([1.0, -1.0, -1.0])
        current = sim.data.site_xmat[sim.site].reshape(3, 3)
        action[3:6] = np.clip(rotation_error(desired, current) / STEP_RAD, -1.0, 1.0)
        action[6] = gripper
        return action


class TwinHighShelfExpert(TwinTargetGraspExpert):
    """Pick the cube as above; carry it up over the shelf spot (lift first, then across), turn it
    to the spot's yaw (modulo 90 deg, the nearest), lower it onto the spot, open once it sits on
    the shelf, wait for the fingers to open and rise away; after the last cube it holds there
    unless that cube fell to the table, which is then picked again from wherever it lies."""

    CARRY_M = 0.025

    def __init__(self) -> None:
        super().__init__()
        self.released = False
        self.released_item = -1

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        super().reset(env, rng)
        self.released = False

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        sim = env.unwrapped
        item = sim.next_item()
        grip, grip_yaw = sim.grip_pos(), sim.grip_yaw()
        released_on_table = sim.item_pos(self.released_item)[2] < HALF_TABLE_Z if self.released else True
        last = self.released_item == len(sim.items) - 1  # the last cube placed: the task is done, never re-pick
        if self.released and not released_on_table and (item == self.released_item or last):
            # wait for the fingers to open (a cube rises with half-open fingers), then rise
            rise = sim.finger_opening() >= OPEN_BEFORE_RISE_M
            goal = np.array([grip[0], grip[1], sim.next_spot()[0][2] + self.CARRY_M + 0.03]) if rise else grip
            return self._servo(sim, grip, grip_yaw, goal, grip_yaw, -1.0)
        self.released = False
        return super().act(obs, env)

    def carry(self, sim, grip: np.ndarray, grip_yaw: float, cube: np.ndarray) -> np.ndarray:
        item = sim.next_item()
        spot, spot_yaw = sim.next_spot()
        yaw = grip_yaw if spot_yaw is None else grip_yaw + _wrap_quarter(spot_yaw - sim.item_yaw(item))
        offset = grip[2] - cube[2]  # the grip site's height over the cube's centre, as grasped
        carry_z = spot[2] + offset + self.CARRY_M
        xy_error = float(np.linalg.norm(spot[:2] - cube[:2]))
        aligned = xy_error <= ALIGN_M and abs(_wrap(yaw - grip_yaw)) <= ALIGN_RAD
        if not aligned:
            if grip[2] < carry_z - 0.005 and xy_error > 0.02:
                return self._servo(sim, grip, grip_yaw, np.array([grip[0], grip[1], carry_z]), yaw, 1.0)
            goal = np.array([grip[0] + spot[0] - cube[0], grip[1] + spot[1] - cube[1], carry_z])
            return self._servo(sim, grip, grip_yaw, goal, yaw, 1.0)
        if cube[2] - spot[2] <= RELEASE_ABOVE_M:
            self.released, self.released_item = True, item
            return self._servo(sim, grip, grip_yaw, grip, yaw, -1.0)
        goal = np.array([grip[0] + spot[0] - cube[0], grip[1] + spot[1] - cube[1], spot[2] + offset + 0.0005])  # no pressing down: a pressed stack springs back
        return self._servo(sim, grip, grip_yaw, goal, yaw, 1.0)


HALF_TABLE_Z = 0.02  # a cube centre below this lies on the table
OPEN_BEFORE_RISE_M = 0.030  # finger opening (of 0.034) before rising from a released cube
RELEASE_ABOVE_M = 0.0025  # open once the carried cube is this close above its spot


def _wrap_quarter(angle: float) -> float:
    return float((angle + np.pi / 4) % (np.pi / 2) - np.pi / 4)


class TwinStackingExpert(TwinHighShelfExpert):
    """Stacking: the High-Shelf expert with the env's next block and its spot on the stack."""
