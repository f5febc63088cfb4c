"""`ManiSkillVectorEnv`: ManiSkill's own batched environment (`num_envs` scenes in one
simulation, meant for the GPU backend) behind gymnasium's VectorEnv API, with the harness's
task contract per env: flat float32 observations (N, D) in ManiSkillEnv's layout, Box(-1, 1)
actions (N, A), `infos["success"]` (N,) bool and `infos["stage"]` (N,) int from the batched
stage functions (tasks/maniskill/stages_batched.py), `truncations` True for every env at the
horizon, `terminations` always False.

Resets: `reset(seed=s)` gives env i ManiSkill's episode seed s + i (gymnasium's convention for
an int seed), `reset(seed=[s0, s1, ...])` one seed per env. Every env shares the horizon and
none terminates early, so the batch ends together; the step after that resets all of them
(gymnasium's NEXT_STEP autoreset: that step returns the reset observations, zero rewards).

Status: tested on the CPU backend with a batch of one (tests/test_tasks_maniskill.py: the same
observations, success and stage labels as ManiSkillEnv); batches on the GPU backend are untested
(no GPU where this was written). ManiSkill's GPU PhysX is not bit-identical to its CPU PhysX.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from harness.errors import UserError
from tasks.maniskill.env import DEPTH_MAX_M, OBS_MODES, check_vulkan, import_maniskill, make_ms_env

BatchedStageFn = Callable[[Any, Mapping[str, Any]], np.ndarray]


def _numpy(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value)


def flatten_batch(obs: Mapping[str, Any], num_envs: int, obs_mode: str, camera: str) -> np.ndarray:
    """(N, D) float32: every env's observation in ManiSkillEnv's layout (agent, extra, then image)."""
    parts: list[np.ndarray] = []
    for group in ("agent", "extra"):
        for value in obs.get(group, {}).values():
            for leaf in value.values() if isinstance(value, Mapping) else (value,):
                parts.append(_numpy(leaf).reshape(num_envs, -1).astype(np.float32))
    if obs_mode == "rgbd":
        cam = obs["sensor_data"][camera]
        rgb = _numpy(cam["rgb"]).astype(np.float32) / 255.0  # N, H, W, 3
        depth = np.clip(_numpy(cam["depth"]).astype(np.float32) / 1000.0 / DEPTH_MAX_M, 0.0, 1.0)  # N, H, W, 1
        parts.append(np.concatenate([rgb, depth], axis=-1).transpose(0, 3, 1, 2).reshape(num_envs, -1))
    return np.concatenate(parts, axis=1).astype(np.float32, copy=False)


class ManiSkillVectorEnv(gym.vector.VectorEnv):
    metadata: dict[str, Any] = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, env_id: str, horizon: int, num_envs: int, stage_fn: BatchedStageFn, *, obs_mode: str = "state", camera: str = "base_camera", **make: Any) -> None:
        """`make`: control_mode, sim_backend (default gpu), render_backend, make_kwargs (as ManiSkillEnv)."""
        if horizon < 1 or num_envs < 1:
            raise ValueError(f"horizon and num_envs must be >= 1, got {horizon}, {num_envs}")
        if obs_mode not in OBS_MODES:
            raise UserError(f"unknown obs_mode {obs_mode!r} (valid: {', '.join(OBS_MODES)})")
        import_maniskill()
        check_vulkan()
        self.num_envs = int(num_envs)
        self.horizon = int(horizon)
        self.obs_mode, self.camera = obs_mode, camera
        self._stage_fn = stage_fn
        self.ms_env = make_ms_env(
            env_id, self.horizon, obs_mode, make.get("control_mode", "pd_ee_delta_pose"), make.get("sim_backend", "gpu"), make.get("render_backend"), make.get("make_kwargs"), num_envs=self.num_envs
        )
        self.ms = self.ms_env.unwrapped
        raw, _ = self.ms_env.reset(seed=list(range(self.num_envs)))
        dim = flatten_batch(raw, self.num_envs, obs_mode, camera).shape[1]
        act_dim = int(np.prod(self.ms.single_action_space.shape))
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(dim,), dtype=np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(act_dim,), dtype=np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._t = 0
        self._needs_reset = False
        self._rng = np.random.default_rng()

    def _infos(self, ms_info: Mapping[str, Any]) -> dict[str, Any]:
        success = _numpy(ms_info["success"]).reshape(self.num_envs).astype(bool)
        return {"success": success, "stage": np.asarray(self._stage_fn(self.ms, ms_info), dtype=np.int64).reshape(self.num_envs)}

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None:
            seeds = [int(s) for s in self._rng.integers(0, 2**31 - 1, size=self.num_envs)]
        elif isinstance(seed, int | np.integer):
            self._rng = np.random.default_rng(int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset(seed=...) got {len(seeds)} seeds for {self.num_envs} envs")
        raw, ms_info = self.ms_env.reset(seed=seeds)
        self._t = 0
        self._needs_reset = False
        return flatten_batch(raw, self.num_envs, self.obs_mode, self.camera), self._infos(ms_info)

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        import torch

        if self._needs_reset:  # NEXT_STEP autoreset: the whole batch ended together
            obs, infos = self.reset()
            zeros = np.zeros(self.num_envs, dtype=bool)
            return obs, np.zeros(self.num_envs, dtype=np.float32), zeros, zeros.copy(), infos
        command = np.clip(np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1), -1.0, 1.0)
        raw, reward, _, _, ms_info = self.ms_env.step(torch.from_numpy(command).to(self.ms.device))
        self._t += 1
        truncated = np.full(self.num_envs, self._t >= self.horizon)
        self._needs_reset = bool(truncated[0])
        rewards = _numpy(reward).reshape(self.num_envs).astype(np.float32)
        return flatten_batch(raw, self.num_envs, self.obs_mode, self.camera), rewards, np.zeros(self.num_envs, dtype=bool), truncated, self._infos(ms_info)

    def close_extras(self, **kwargs: Any) -> None:
        self.ms_env.close()
