"""`RobosuiteEnv`: a robosuite manipulation environment as a flat-observation `gymnasium.Env`.

Contract (harness/task_api.py): flat float32 observations, Box(-1, 1, (7,)) actions,
`info["success"]` from robosuite's own `_check_success()`, `info["stage"]` from a stage
function of privileged state, seeded resets, `truncated=True` at the horizon,
`terminated` always False, `get_state()` the flattened MuJoCo state.

Observation layout: the robomimic low-dim keys, concatenated in this order (which is also
their alphabetical order, the order h5py lists a robomimic dataset's `obs` group in):

    object               robosuite's "object-state" (task-specific size)
    robot0_eef_pos       3
    robot0_eef_quat      4 (xyzw)
    robot0_gripper_qpos  2

Seeding: robosuite 1.5 draws every reset-time random number (object placements, robot
joint noise, which object is used) from one `numpy.random.Generator`, `env.rng`, that the
placement samplers hold a reference to. We therefore never replace it: `reset(seed=s)`
overwrites its bit-generator state in place with the state of `default_rng(s')`, where s'
is drawn from the gymnasium `np_random` that `seed=s` re-seeds. `reset()` without a seed
draws s' from the same `np_random`, so a seeded reset followed by unseeded ones replays.
"""

from __future__ import annotations

import json
import logging
import sys
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np

ROBOSUITE_LOGGER = "robosuite_logs"
OBS_KEYS: tuple[str, ...] = ("object", "robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos")
ACTION_DIM = 7

StageFn = Callable[[Any], int]


def robosuite_kwargs(env_name: str) -> dict[str, Any]:
    """The keyword arguments every task passes to `robosuite.make` (besides the controller).

    robosuite's own horizon is effectively infinite (`ignore_done=True` and a huge
    `horizon`); the adapter truncates episodes itself.
    """
    return {
        "env_name": env_name,
        "robots": "Panda",
        "use_object_obs": True,
        "use_camera_obs": False,
        "has_renderer": False,
        "has_offscreen_renderer": False,
        "reward_shaping": True,
        "control_freq": 20,
        "ignore_done": True,
        "hard_reset": False,
        "horizon": 1_000_000,
        "seed": 0,
    }


def import_robosuite() -> ModuleType:
    """Import robosuite without its import-time console noise.

    robosuite 1.5 logs warnings about a missing private macro file and optional packages
    (robosuite_models, mink) on every import, and an INFO line per controller load; none of
    them concern these tasks. Its logger is muted during the import and left at WARNING.
    """
    logger = logging.getLogger(ROBOSUITE_LOGGER)
    if "robosuite" not in sys.modules:
        logger.disabled = True
        try:
            import robosuite  # noqa: F401
        finally:
            logger.disabled = False
    logger.setLevel(logging.WARNING)
    return sys.modules["robosuite"]


def osc_pose_controller_config() -> dict[str, Any]:
    """robosuite 1.5's default Panda controller: the BASIC composite controller with one arm part,
    OSC_POSE (delta inputs in the base frame). Unlike the generic BASIC file it configures no
    torso/head/base/legs parts, which robosuite would warn about for a Panda."""
    robosuite = import_robosuite()
    config = robosuite.load_composite_controller_config(robot="Panda")
    if config["type"] != "BASIC":
        raise RuntimeError(f"robosuite's default Panda controller is {config['type']}, expected BASIC")
    arm = config["body_parts"]["right"]
    if arm["type"] != "OSC_POSE" or arm["input_type"] != "delta":
        raise RuntimeError(f"robosuite's BASIC controller arm is {arm['type']}/{arm['input_type']}, expected OSC_POSE/delta")
    return config


def make_robosuite(env_name: str) -> Any:
    """Construct the raw robosuite environment (slow: ~0.3-2.5 s, the first one in a process is slowest)."""
    robosuite = import_robosuite()
    kwargs = robosuite_kwargs(env_name)
    name = kwargs.pop("env_name")
    return robosuite.make(name, controller_configs=osc_pose_controller_config(), **kwargs)


class RobosuiteEnv(gym.Env):
    """A robosuite environment behind the harness's task contract (see module docstring)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, env_name: str, horizon: int, stage_fn: StageFn, num_stages: int) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        self.env_name = env_name
        self.horizon = int(horizon)
        self.num_stages = int(num_stages)
        self._stage_fn = stage_fn
        self.sim_env = make_robosuite(env_name)
        # compile the model once more from its own saved MJCF, as a replay from a demo's
        # `model_file` does: the XML rounds some derived numbers (a cube's mass by ~2e-6), and
        # the live env must simulate the model the file describes
        self.sim_env.reset_from_xml_string(self.sim_env.edit_model_xml(self.sim_env.sim.model.get_xml()))
        model = self.sim_env.sim.model._model
        self._compiled_body_pose = (model.body_pos.copy(), model.body_quat.copy())
        raw = self.sim_env.reset()
        self.obs_keys: tuple[str, ...] = OBS_KEYS
        self.obs_key_sizes: tuple[int, ...] = tuple(int(np.asarray(raw[_raw_key(key)]).size) for key in OBS_KEYS)
        size = sum(self.obs_key_sizes)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(ACTION_DIM,), dtype=np.float32)
        self._t = 0
        self._raw_obs: Mapping[str, np.ndarray] = raw

    # -- the gymnasium API ------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(0, 2**63 - 1))
        self.sim_env.rng.bit_generator.state = np.random.default_rng(episode_seed).bit_generator.state
        self.sim_env.reset()
        self._raw_obs = self._start_as_restored()
        self._t = 0
        return self.flatten_obs(self._raw_obs), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        command = np.clip(np.asarray(action, dtype=np.float64).reshape(ACTION_DIM), -1.0, 1.0)
        self._raw_obs, reward, _, _ = self.sim_env.step(command)
        self._t += 1
        truncated = self._t >= self.horizon
        return self.flatten_obs(self._raw_obs), float(reward), False, truncated, self._info()

    def _start_as_restored(self) -> Mapping[str, np.ndarray]:
        """Put the freshly reset episode in the state robomimic's `reset_to` restores it to, so the
        logs replay from their model XML and `states[0]` alone (tasks/README.md, "Replay").

        robosuite's controllers cache the arm's state (pose, Jacobian, mass matrix, null-space
        target) when they are loaded and refresh it only after their first control step. A
        restore loads them during `reset_from_xml_string`'s deterministic reset, at the noise-free
        `init_qpos`, and then writes `states[0]` into a reset MuJoCo data. We do the same here,
        without recompiling the model: the robots are reset deterministically from a reset data,
        then the episode's sampled state (arm noise, object placements) is written back.
        """
        sim = self.sim_env.sim
        self._round_reset_body_poses()
        state = np.asarray(sim.get_state().flatten())
        sim.reset()
        for robot in self.sim_env.robots:
            robot.reset(deterministic=True, rng=self.sim_env.rng)
        sim.reset()
        sim.set_state_from_flattened(state)
        sim.forward()
        return self.sim_env._get_observations(force_update=True)

    def _round_reset_body_poses(self) -> None:
        """Round the body poses this reset randomised (Door's frame) as the saved MJCF writes
        them (6 significant digits) and normalise the quaternions as MuJoCo's compiler does, so
        the episode runs on the model its `model_file` compiles to (unrounded, a 4e-7 difference
        in the door's pose grows to 0.7 over 200 steps of latch contact)."""
        model = self.sim_env.sim.model._model
        pos0, quat0 = self._compiled_body_pose
        for body in np.nonzero((model.body_pos != pos0).any(axis=1) | (model.body_quat != quat0).any(axis=1))[0]:
            model.body_pos[body] = [float(f"{x:.6g}") for x in model.body_pos[body]]
            quat = np.array([float(f"{x:.6g}") for x in model.body_quat[body]])
            model.body_quat[body] = quat / np.sqrt(np.sum(quat * quat))

    def close(self) -> None:
        self.sim_env.close()

    # -- what the harness and the experts read -------------------------------------------------

    @property
    def raw_obs(self) -> Mapping[str, np.ndarray]:
        """robosuite's observation dict of the current step."""
        return self._raw_obs

    def flatten_obs(self, obs: Mapping[str, np.ndarray]) -> np.ndarray:
        """Flatten a per-key observation (robosuite dict or robomimic dataset keys) in `obs_keys` order.

        Accepts either robomimic's key `object` or robosuite's `object-state`. With arrays of
        shape (T, size) per key (a dataset's episode) the result has shape (T, total).
        """
        parts = []
        for key, size in zip(self.obs_keys, self.obs_key_sizes, strict=True):
            value = np.asarray(obs[key] if key in obs else obs[_raw_key(key)], dtype=np.float32)
            if value.shape[-1:] != (size,) and not (size == 1 and value.ndim == 0):
                raise ValueError(f"observation key {key!r} has shape {value.shape}, expected (..., {size})")
            parts.append(value.reshape(-1) if value.ndim <= 1 else value)
        return np.concatenate(parts, axis=-1)

    def get_state(self) -> np.ndarray:
        """The flattened MuJoCo state (time, qpos, qvel), as robomimic stores `states`."""
        return np.asarray(self.sim_env.sim.get_state().flatten())

    def replay_attrs(self) -> dict[str, str]:
        """What robomimic stores per demo for `reset_to`: the current model's MJCF (with this
        reset's randomised body poses, e.g. Door's) and robosuite's episode metadata (JSON)."""
        return {"model_file": self.sim_env.sim.model.get_xml(), "ep_meta": json.dumps(self.sim_env.get_ep_meta())}

    def check_success(self) -> bool:
        return bool(self.sim_env._check_success())

    def stage(self) -> int:
        stage = int(self._stage_fn(self.sim_env))
        if not 0 <= stage < self.num_stages:
            raise RuntimeError(f"{self.env_name}: stage function returned {stage}, outside 0..{self.num_stages - 1}")
        return stage

    def _info(self) -> dict[str, Any]:
        return {"success": self.check_success(), "stage": self.stage()}


def _raw_key(key: str) -> str:
    return "object-state" if key == "object" else key
