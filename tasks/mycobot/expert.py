"""The real tasks' scripted expert: follows the task's calibrated waypoints (tasks/mycobot/logic.py)
closed-loop on the *measured* end-effector coords, so it recovers from action noise wherever that
leaves the arm. A waypoint is reached within 3 mm and 3 deg; it then holds there for the
waypoint's settle steps (gripper closing/opening) before the next one. After the last waypoint
it holds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

REACH_MM = 3.0
REACH_DEG = 3.0


class WaypointExpert:
    def __init__(self) -> None:
        self.index = 0
        self.settle = 0
        self.waypoints: list = []

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None:
        self.waypoints = env.unwrapped.logic.waypoints()
        self.index = 0
        self.settle = 0

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray:
        base = env.unwrapped
        config = base.config
        coords = base.state.coords
        target, gripper, settle_steps = self.waypoints[min(self.index, len(self.waypoints) - 1)]
        position_error = target[:3] - coords[:3]
        rotation_error = (target[3:] - coords[3:] + 180.0) % 360.0 - 180.0
        arrived = np.linalg.norm(position_error) <= REACH_MM and np.all(np.abs(rotation_error) <= REACH_DEG)
        if arrived and self.index < len(self.waypoints):
            self.settle += 1
            if self.settle > settle_steps:
                self.index += 1
                self.settle = 0
        action = np.zeros(7, dtype=np.float32)
        action[:3] = np.clip(position_error / config.step_mm, -1.0, 1.0)
        action[3:6] = np.clip(rotation_error / config.step_deg, -1.0, 1.0)
        action[6] = gripper
        return action
