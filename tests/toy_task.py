"""A tiny, fast task used only by the harness-core tests (runner, store, resume): a point in
the plane must reach a goal. It follows the task contract exactly; the robosuite tasks are
tested separately and end to end."""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np

from harness.registry import register_task
from harness.task_api import Task

STEP_SLEEP_S = float(os.environ.get("TOY_STEP_SLEEP_S", "0"))


class PointReachEnv(gym.Env):
    obs_keys = ("object", "robot0_eef_pos")
    obs_key_sizes = (2, 2)

    def __init__(self, horizon: int) -> None:
        self.horizon = horizon
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.pos = np.zeros(2)
        self.goal = np.zeros(2)
        self.t = 0

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.goal, self.pos]).astype(np.float32)

    def _info(self) -> dict:
        dist = float(np.linalg.norm(self.goal - self.pos))
        return {"success": dist < 0.1, "stage": 0 if dist > 0.5 else (1 if dist >= 0.1 else 2)}

    def get_state(self) -> np.ndarray:
        return np.concatenate([self.pos, self.goal, [self.t]])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-1, 1, 2)
        self.goal = self.np_random.uniform(-1, 1, 2)
        self.t = 0
        return self._obs(), self._info()

    def step(self, action):
        if STEP_SLEEP_S:
            time.sleep(STEP_SLEEP_S)  # $TOY_STEP_SLEEP_S: a slow run, for tests that kill a worker mid-run
        self.pos = self.pos + 0.1 * np.clip(action, -1, 1)
        self.t += 1
        info = self._info()
        reward = -float(np.linalg.norm(self.goal - self.pos))
        return self._obs(), reward, False, self.t >= self.horizon, info


class PointReachExpert:
    def reset(self, env, rng) -> None:
        pass

    def act(self, obs, env):
        return np.clip((obs[:2] - obs[2:]) * 5.0, -1, 1).astype(np.float32)


@register_task("toy_reach")
class ToyReachTask(Task):
    name = "toy_reach"
    suite = "toy"
    max_step_reward = 0.0  # the reward is minus the distance to the goal
    paper_name = "Toy"
    stage_names = ("far", "near", "at goal")
    default_horizon = 30

    def make_env(self, horizon: int, **options) -> gym.Env:
        return PointReachEnv(horizon)

    def make_expert(self) -> PointReachExpert:
        return PointReachExpert()


TOY_IMAGE_SHAPE = (2, 36, 36)  # the smallest size the harness CNN (kernels 8/4/3, strides 4/2/1) takes


class PointReachImageEnv(PointReachEnv):
    """The same task seen through a picture: proprioception (the point) + a 2x36x36 image
    whose channel 0 shows the goal and channel 1 the point as Gaussian blobs. The goal is in
    the pixels only, as the object is in ManiSkill's rgbd mode."""

    obs_keys = ("robot0_eef_pos", "image")
    obs_key_sizes = (2, int(np.prod(TOY_IMAGE_SHAPE)))

    def __init__(self, horizon: int) -> None:
        super().__init__(horizon)
        self.image_shape = TOY_IMAGE_SHAPE
        self.image_offset = 2
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2 + int(np.prod(TOY_IMAGE_SHAPE)),), np.float32)
        axis = np.linspace(-1.2, 1.2, TOY_IMAGE_SHAPE[1])
        self._grid = np.stack(np.meshgrid(axis, axis, indexing="xy"), axis=-1)

    def _blob(self, point: np.ndarray) -> np.ndarray:
        return np.exp(-((self._grid - point) ** 2).sum(-1) / 0.02)

    def _obs(self) -> np.ndarray:
        image = np.stack([self._blob(self.goal), self._blob(self.pos)])
        return np.concatenate([self.pos, image.ravel()]).astype(np.float32)


class PointReachStateExpert(PointReachExpert):
    """Reads the goal from the simulator (privileged), not from the observation."""

    def act(self, obs, env):
        raw = env.unwrapped
        return np.clip((raw.goal - raw.pos) * 5.0, -1, 1).astype(np.float32)


@register_task("toy_reach_rgbd")
class ToyReachImageTask(ToyReachTask):
    name = "toy_reach_rgbd"
    image_shape = TOY_IMAGE_SHAPE

    def make_env(self, horizon: int, **options) -> gym.Env:
        return PointReachImageEnv(horizon)

    def make_expert(self) -> PointReachStateExpert:
        return PointReachStateExpert()


ToyReachTask.obs_variants = {"state": "toy_reach", "rgbd": "toy_reach_rgbd"}


def toy_goal_view(self, env):
    """A goal view for the toy task (goal = the point's target, a 0.1 box around it: a proxy of its
    0.1 radius), so HER's resume is tested in-process in seconds."""
    from tasks.robosuite.goals import GoalSpace, GoalView

    tol = np.full(2, 0.1, np.float32)
    space = GoalSpace("toy_reach", lambda o: np.asarray(o, np.float32)[..., 2:4].copy(), lambda o: np.asarray(o, np.float32)[..., 0:2].copy(), -tol, tol, False, ("x", "y"))
    return GoalView(env, space)


def toy_primitive_view(self, env):
    """A primitive view for the toy task: the point is the "end effector" (obs 2:4, moved 0.1 a
    unit by actions 0:2) in the box [-1, 1]^2; every positional primitive's keypoint is the goal."""
    from harness.primitive_view import PrimitiveView

    raw = env.unwrapped
    box = np.ones(2)
    return PrimitiveView(slice(2, 4), slice(0, 2), 0.1, -box, box, lambda: {n: raw.goal[None].copy() for n in ("reach", "grasp", "push")}, np.full(2, 0.05), 2)


class PointReachFaultyEnv(PointReachEnv):
    """The toy env, except that a training episode (README: training reset seeds are
    1000000·(s+1) + j, below the offline logs' 10000000 + ...) fails at its first step: a job
    that passes every pre-flight check and then fails inside `train()`."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.faulty = seed is not None and 1_000_000 <= seed < 10_000_000
        return super().reset(seed=seed, options=options)

    def step(self, action):
        if self.faulty:
            raise RuntimeError("simulated env fault in a training episode")
        return super().step(action)


@register_task("toy_reach_faulty")
class ToyReachFaultyTask(ToyReachTask):
    name = "toy_reach_faulty"

    def make_env(self, horizon: int, **options) -> gym.Env:
        return PointReachFaultyEnv(horizon)


class PointReachCompiledStepEnv(PointReachEnv):
    """The toy env with a training step that behaves like a numba function under a stop signal:
    a KeyboardInterrupt raised while it runs comes out as a SystemError caused by it. A training
    step (reset seeds as in PointReachFaultyEnv) takes 0.5 s, so that a signal lands inside it,
    and marks $TOY_IN_STEP_DIR/<pid> when it starts."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.training = seed is not None and 1_000_000 <= seed < 10_000_000
        return super().reset(seed=seed, options=options)

    def step(self, action):
        if self.training:
            marks = os.environ.get("TOY_IN_STEP_DIR")
            if marks:
                open(os.path.join(marks, str(os.getpid())), "w").close()
            try:
                time.sleep(0.5)  # the "compiled" part
            except KeyboardInterrupt as stop:
                raise SystemError("CPUDispatcher(<function step>) returned a result with an exception set") from stop
        return super().step(action)


@register_task("toy_reach_compiled")
class ToyReachCompiledTask(ToyReachTask):
    name = "toy_reach_compiled"

    def make_env(self, horizon: int, **options) -> gym.Env:
        return PointReachCompiledStepEnv(horizon)
