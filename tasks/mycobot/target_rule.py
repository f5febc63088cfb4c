"""Where the next streamed target may be (pure maths; `SafeArm` applies it to every target it sends).

- Position: the previous commanded target plus the step's delta, clipped to the workspace box,
  then pulled towards the *measured* position so that it is at most `max_lead_mm` from it (from
  the measured position clipped to the box, which is the measured position itself while the arm
  is inside the box). Both points lie in the box and the box is convex, so the target does too.
  The pull is the projection onto a ball around the measured position, so it never lengthens a
  step whose start was within the ball: consecutive targets are at most one step apart.
- Orientation: rx, ry, rz as deviations from the home orientation (wrapped to +-180 deg), clipped
  to `orientation_limits_deg` and to within `max_lead_deg` of the measured deviation (per axis).

A blocked arm therefore cannot wind the target up: it stays within the lead of where the arm is,
and `SafeArm`'s tracking check stops the arm when the error persists.
"""

from __future__ import annotations

import numpy as np

from tasks.mycobot.config_types import ArmConfig


def wrap_deg(values: np.ndarray) -> np.ndarray:
    return (np.asarray(values, dtype=float) + 180.0) % 360.0 - 180.0


def box_bounds(config: ArmConfig) -> tuple[np.ndarray, np.ndarray]:
    box = config.box()
    return np.array([box[a][0] for a in "xyz"]), np.array([box[a][1] for a in "xyz"])


def next_target(previous: np.ndarray, delta: np.ndarray, measured: np.ndarray, config: ArmConfig) -> np.ndarray:
    """The target after `previous` moved by `delta` (mm, deg; six values), given the measured coords."""
    low, high = box_bounds(config)
    target = np.empty(6)
    target[:3] = np.clip(np.asarray(previous[:3], dtype=float) + delta[:3], low, high)
    anchor = np.clip(np.asarray(measured[:3], dtype=float), low, high)
    lead = target[:3] - anchor
    distance = float(np.linalg.norm(lead))
    if distance > config.max_lead_mm:
        target[:3] = anchor + lead * (config.max_lead_mm / distance)
    home = np.asarray(config.home[3:], dtype=float)
    limits = np.array([config.orientation_limits_deg[a] for a in ("rx", "ry", "rz")], dtype=float)
    deviation = np.clip(wrap_deg(np.asarray(previous[3:], dtype=float) + delta[3:] - home), -limits, limits)
    measured_deviation = np.clip(wrap_deg(np.asarray(measured[3:], dtype=float) - home), -limits, limits)
    deviation = np.clip(deviation, measured_deviation - config.max_lead_deg, measured_deviation + config.max_lead_deg)
    target[3:] = wrap_deg(home + deviation)
    return target


def approach_delta(previous: np.ndarray, goal: np.ndarray, step_mm: float, step_deg: float) -> np.ndarray:
    """The delta from `previous` towards `goal` along a straight line: at most `step_mm` long, each
    rotation at most `step_deg` (the homing approach streams these)."""
    delta = np.empty(6)
    move = np.asarray(goal[:3], dtype=float) - np.asarray(previous[:3], dtype=float)
    distance = float(np.linalg.norm(move))
    delta[:3] = move if distance <= step_mm else move * (step_mm / distance)
    delta[3:] = np.clip(wrap_deg(np.asarray(goal[3:], dtype=float) - np.asarray(previous[3:], dtype=float)), -step_deg, step_deg)
    return delta
