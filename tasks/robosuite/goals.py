"""Goal-conditioned views of the robosuite tasks, for HER-style methods.

`make_goal_view(task_name, env)` wraps a task env (flat observations, any harness wrappers
around it) in a `GoalView`: a gymnasium env with dict observations

    observation    the task's flat observation, unchanged
    achieved_goal  what the scene has achieved, a function of the flat observation only
    desired_goal   the task's goal, a function of the flat observation and fixed scene constants

and the sparse goal reward of the SB3/HER convention, 0 on success and -1 otherwise, from a
vectorised `compute_reward(achieved_goal, desired_goal, info)` ([..., G] in, [...] out).
`goal_obs(flat_obs)` converts flat observations (one step or a [T, D] batch, e.g. logged
episodes or an evaluator's observation) to the same dict; `goal_success` gives the boolean.

A goal is a point `d` in goal space with a per-dimension tolerance window: the goal is
reached when `d + low <= achieved <= d + high` in every dimension (`low <= 0 <= high`, infinite
for one-sided tests), so an achieved goal used as its own desired goal (HER's relabelling) is
always a success. Per task (obs layout: tasks/README.md; constants read from the simulator):

- lift: G = 1, cube height; desired = table + 0.04 m, one-sided (>=). robosuite's own check,
  exactly (its `>` vs our `>=` differs only on the boundary).
- door_open: G = 1, hinge angle; desired = 0.3 rad, one-sided (>=). Exact.
- pick_place: G = 4, can position and a "gripper away" flag (grip site farther than
  atanh(0.4)/10 = 4.24 cm from the can: robosuite's `r_reach < 0.6`); desired = the centre of
  the can's quadrant of the target bin (x, y half-widths of the quadrant, z within the bin's
  0.1 m band) and flag 1 (flag >= 1). Exact: robosuite's quadrant box and reach test.
- nut_assembly: G = 4, nut position and the same "gripper away" flag; desired = the square peg's
  x, y (+-3 cm), height at most table + 0.05 m (one-sided) and flag 1. Exact: robosuite's
  `on_peg` and reach test. robosuite's check tests no orientation (the nut can only get that
  low around the peg when it is turned square to it), so none is needed here; an orientation
  goal could not be expressed by HER's relabelling of positions anyway.
- block_stack: G = 4, cube A position and a "released" flag; desired = cube B's position plus the
  two half-heights in z (A resting on B), +-3 cm in x, y, +-1 cm in z, flag 1. A PROXY:
  robosuite tests contact (A touching B) and "not grasped" (finger-pad contacts), which positions
  cannot express; "released" is the finger opening (qpos[0] - qpos[1]) wider than cube A plus
  2 mm. Its agreement with robosuite's check is measured on the offline logs (methods/HER.md):

      harness bench goal_agreement --set task=block_stack --set budget=quick --set episodes=10

Observations and goals are float32; thresholds at exactly a boundary may round either way.
"Exact" is per state: robosuite's observations lag the state its success check reads by one
physics substep (2 ms), so on the step where an object crosses a threshold (the first success
step of a falling nut, say) the goal computed from the observation can still disagree.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

GRIPPER_AWAY = math.atanh(0.4) / 10.0  # robosuite: r_reach = 1 - tanh(10 d) < 0.6  <=>  d > atanh(0.4) / 10
RELEASED_MARGIN = 0.002  # block_stack proxy: finger opening wider than cube A by this much (chosen on the seed-0 logs, methods/HER.md)


@dataclass(frozen=True)
class GoalSpace:
    """One task's goal space: achieved/desired goals from flat observations and the success window."""

    task: str
    achieved: Callable[[np.ndarray], np.ndarray]  # flat obs [..., D] -> [..., G]
    desired: Callable[[np.ndarray], np.ndarray]  # flat obs [..., D] -> [..., G]
    low: np.ndarray  # [G] <= 0
    high: np.ndarray  # [G] >= 0
    exact: bool  # True when the goal test is robosuite's own success check
    names: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.low)

    def success(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        """Vectorised goal test: [..., G], [..., G] -> bool [...]."""
        achieved = np.asarray(achieved_goal, dtype=np.float32)
        desired = np.asarray(desired_goal, dtype=np.float32)
        delta = achieved - desired
        return np.all((delta >= self.low) & (delta <= self.high), axis=-1)


def _constant(value: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    goal = np.asarray(value, dtype=np.float32)

    def desired(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        return np.broadcast_to(goal, obs.shape[:-1] + goal.shape).copy()

    return desired


def _flag(condition: np.ndarray) -> np.ndarray:
    return np.asarray(condition, dtype=np.float32)[..., None]


def _eef_slice(env: Any) -> slice:
    """robot0_eef_pos right after the task-specific `object` block."""
    start = int(env.obs_key_sizes[0])
    return slice(start, start + 3)


def _gripper_slice(env: Any) -> slice:
    start = int(sum(env.obs_key_sizes[:3]))
    return slice(start, start + 2)


def lift_goal(env: Any) -> GoalSpace:
    sim = env.sim_env
    target = float(sim.model.mujoco_arena.table_offset[2]) + 0.04
    inf = np.inf
    return GoalSpace(
        "lift",
        achieved=lambda obs: np.asarray(obs, dtype=np.float32)[..., 2:3].copy(),
        desired=_constant([target]),
        low=np.array([0.0], np.float32),
        high=np.array([inf], np.float32),
        exact=True,
        names=("cube_z",),
    )


def door_open_goal(env: Any) -> GoalSpace:
    return GoalSpace(
        "door_open",
        achieved=lambda obs: np.asarray(obs, dtype=np.float32)[..., 6:7].copy(),
        desired=_constant([0.3]),
        low=np.array([0.0], np.float32),
        high=np.array([np.inf], np.float32),
        exact=True,
        names=("hinge_angle",),
    )


def _position_and_away(pos: slice, eef: slice) -> Callable[[np.ndarray], np.ndarray]:
    def achieved(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        dist = np.linalg.norm(obs[..., pos].astype(np.float64) - obs[..., eef], axis=-1)
        return np.concatenate([obs[..., pos], _flag(dist > GRIPPER_AWAY)], axis=-1)

    return achieved


def pick_place_goal(env: Any) -> GoalSpace:
    sim = env.sim_env
    bin_id = int(sim.object_id)
    x_low, y_low = float(sim.bin2_pos[0]), float(sim.bin2_pos[1])
    if bin_id in (0, 2):
        x_low -= sim.bin_size[0] / 2
    if bin_id < 2:
        y_low -= sim.bin_size[1] / 2
    half_x, half_y, half_z = sim.bin_size[0] / 4, sim.bin_size[1] / 4, 0.05
    centre = [x_low + half_x, y_low + half_y, float(sim.bin2_pos[2]) + half_z, 1.0]
    return GoalSpace(
        "pick_place",
        achieved=_position_and_away(slice(7, 10), _eef_slice(env)),
        desired=_constant(centre),
        low=np.array([-half_x, -half_y, -half_z, 0.0], np.float32),
        high=np.array([half_x, half_y, half_z, np.inf], np.float32),
        exact=True,
        names=("can_x", "can_y", "can_z", "gripper_away"),
    )


def nut_assembly_goal(env: Any) -> GoalSpace:
    sim = env.sim_env
    peg_body = sim.peg1_body_id if int(sim.nut_id) == 0 else sim.peg2_body_id
    peg = np.array(sim.sim.data.body_xpos[peg_body], dtype=np.float64)
    top = float(sim.table_offset[2]) + 0.05
    return GoalSpace(
        "nut_assembly",
        achieved=_position_and_away(slice(7, 10), _eef_slice(env)),
        desired=_constant([peg[0], peg[1], top, 1.0]),
        low=np.array([-0.03, -0.03, -np.inf, 0.0], np.float32),
        high=np.array([0.03, 0.03, 0.0, np.inf], np.float32),
        exact=True,
        names=("nut_x", "nut_y", "nut_z", "gripper_away"),
    )


def block_stack_goal(env: Any) -> GoalSpace:
    sim = env.sim_env
    half_a, half_b = float(sim.cubeA.size[2]), float(sim.cubeB.size[2])
    released_gap = 2 * float(sim.cubeA.size[0]) + RELEASED_MARGIN
    fingers = _gripper_slice(env)

    def achieved(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        gap = obs[..., fingers.start] - obs[..., fingers.start + 1]
        return np.concatenate([obs[..., 0:3], _flag(gap > released_gap)], axis=-1)

    def desired(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        on_b = obs[..., 7:10] + np.array([0.0, 0.0, half_a + half_b], np.float32)
        return np.concatenate([on_b, np.ones(obs.shape[:-1] + (1,), np.float32)], axis=-1)

    return GoalSpace(
        "block_stack",
        achieved=achieved,
        desired=desired,
        low=np.array([-0.03, -0.03, -0.01, 0.0], np.float32),
        high=np.array([0.03, 0.03, 0.01, np.inf], np.float32),
        exact=False,
        names=("cubeA_x", "cubeA_y", "cubeA_z", "released"),
    )


GOAL_SPACES: dict[str, Callable[[Any], GoalSpace]] = {
    "lift": lift_goal,
    "pick_place": pick_place_goal,
    "block_stack": block_stack_goal,
    "nut_assembly": nut_assembly_goal,
    "door_open": door_open_goal,
}


class GoalView(gym.Wrapper):
    """Dict observations (observation / achieved_goal / desired_goal) and the sparse goal reward.

    `step` returns the goal reward (0 / -1); `info` keeps the task's `success` and `stage` and
    adds `shaped_reward` (the task's own reward) and `goal_success`.
    """

    def __init__(self, env: gym.Env, goals: GoalSpace) -> None:
        super().__init__(env)
        self.goals = goals
        flat = env.observation_space
        bound = np.full(goals.dim, np.inf, np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": flat,
                "achieved_goal": gym.spaces.Box(-bound, bound, dtype=np.float32),
                "desired_goal": gym.spaces.Box(-bound, bound, dtype=np.float32),
            }
        )

    def goal_obs(self, flat_obs: np.ndarray) -> dict[str, np.ndarray]:
        """Flat observation(s) [..., D] -> the dict observation (same leading shape)."""
        obs = np.asarray(flat_obs, dtype=np.float32)
        return {"observation": obs.copy(), "achieved_goal": self.goals.achieved(obs), "desired_goal": self.goals.desired(obs)}

    def goal_success(self, achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        return self.goals.success(achieved_goal, desired_goal)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any = None) -> np.ndarray:
        """Vectorised sparse goal reward: 0.0 where the goal is reached, -1.0 elsewhere."""
        return self.goals.success(achieved_goal, desired_goal).astype(np.float32) - 1.0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        return self.goal_obs(obs), info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        goal_obs = self.goal_obs(obs)
        success = bool(self.goals.success(goal_obs["achieved_goal"], goal_obs["desired_goal"]))
        info = dict(info) | {"shaped_reward": float(reward), "goal_success": success}
        return goal_obs, float(success) - 1.0, terminated, truncated, info


def make_goal_view(task_name: str, env: gym.Env) -> gym.Env:
    """The goal-conditioned view of a robosuite task's env (see the module docstring)."""
    if task_name not in GOAL_SPACES:
        raise NotImplementedError(f"task {task_name!r} offers no goal-conditioned view (robosuite goal views: {', '.join(GOAL_SPACES)})")
    return GoalView(env, GOAL_SPACES[task_name](env.unwrapped))


# -- agreement with robosuite's success check on the offline logs -----------------------------


def measure_agreement(task_name: str, trajectories: list, env: gym.Env) -> dict[str, Any]:
    """Goal success of each logged step's next observation vs the logged `info["success"]`.

    A trajectory's observations are the ones before each action and `successes[t]` is the check
    after step t, so step t is compared on observations[t + 1]; the last step of each episode has
    no stored next observation in `Trajectory` and is left out.
    """
    view = make_goal_view(task_name, env)
    goal = np.concatenate([view.goal_success(**_goals(view, t.observations[1:])) for t in trajectories])
    sim = np.concatenate([np.asarray(t.successes[:-1], dtype=bool) for t in trajectories])
    both = int(np.sum(goal & sim))
    return {
        "task": task_name,
        "exact": view.goals.exact,
        "transitions": int(len(sim)),
        "sim_successes": int(sim.sum()),
        "goal_successes": int(goal.sum()),
        "agreement": float(np.mean(goal == sim)),
        "goal_only": int(np.sum(goal & ~sim)),
        "sim_only": int(np.sum(~goal & sim)),
        "recall": float(both / sim.sum()) if sim.sum() else float("nan"),
        "precision": float(both / goal.sum()) if goal.sum() else float("nan"),
        "episodes": len(trajectories),
        "episode_success_agreement": float(np.mean([bool(g) == t.success_once for g, t in zip(_episode_any(view, trajectories), trajectories, strict=True)])),
    }


def _goals(view: GoalView, obs: np.ndarray) -> dict[str, np.ndarray]:
    goal_obs = view.goal_obs(obs)
    return {"achieved_goal": goal_obs["achieved_goal"], "desired_goal": goal_obs["desired_goal"]}


def _episode_any(view: GoalView, trajectories: list) -> list[bool]:
    return [bool(view.goal_success(**_goals(view, t.observations[1:])).any()) for t in trajectories]
