"""`ManiSkillEnv`: a ManiSkill 3 task (CPU simulation) as a flat-observation `gymnasium.Env`.

Contract (harness/task_api.py): flat float32 observations, Box(-1, 1) actions (ManiSkill's
normalised controller actions: `pd_ee_delta_pose` for the Panda tasks, `pd_joint_delta_pos`
for the D'Claw hand), `info["success"]` from ManiSkill's own `evaluate()` (unwrapped from its
batch-of-one torch tensor to a Python bool), `info["stage"]` from a stage function of
privileged state (tasks/maniskill/stages.py), seeded resets, `truncated=True` at the horizon
(ManiSkill's TimeLimit is set to the same horizon), `terminated` always False (ManiSkill
terminates on success; the protocol does not), `get_state()` ManiSkill's flattened
`get_state()` (actors' and articulations' poses, velocities and joint positions).

Observation layout (`obs_keys`, `obs_key_sizes`, in this order):

- obs_mode "state": ManiSkill's `state_dict` observation flattened in ManiSkill's own order,
  which is exactly ManiSkill's flat `obs_mode="state"` vector: `agent_qpos`, `agent_qvel`
  (+ task-specific agent keys), then the task's `extra_*` keys (tcp pose, object poses, goal,
  relative vectors; booleans as 0/1).
- obs_mode "rgbd": the same agent and extra keys *without* privileged object state (ManiSkill
  leaves it out of image observations), then `image`: one camera's RGB-D as a (4, H, W) array
  (channels r, g, b in [0, 1], then depth in metres / DEPTH_MAX_M clipped to [0, 1]),
  flattened C-order. `image_shape` is (4, H, W) and `image_offset` the index of its first
  element: `obs[..., image_offset:].reshape(-1, *image_shape)` gives the images back.

Seeding: `reset(seed=s)` passes s to ManiSkill (so seed s is ManiSkill's episode seed s);
`reset()` without a seed draws ManiSkill's seed from the gymnasium `np_random` that `seed=s`
re-seeded, so a seeded reset followed by unseeded ones replays.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from harness.errors import UserError

DEPTH_MAX_M = 2.0  # depth normalisation: metres mapped to 1.0 (farther is clipped)
IMAGE_SIZE = 128  # the paper's image observations: 128 x 128
OBS_MODES = ("state", "rgbd")
INSTALL_HINT = "pip install mani-skill==3.0.1 'numpy<2'"
VULKAN_FIX = (
    "ManiSkill needs a Vulkan device even for CPU simulation and none was found (SAPIEN: {error}){icd}: "
    "run `bash .ci/mesa_system_deps.sh` (Debian 12: apt-get install -y -t bookworm-backports libvulkan1 mesa-vulkan-drivers, "
    "i.e. Mesa >= 23 lavapipe; Debian 13: apt-get install -y libvulkan1 mesa-vulkan-drivers), or install a GPU driver with Vulkan; see tasks/maniskill/README.md"
)

StageFn = Callable[[Any, Mapping[str, Any]], int]


def import_maniskill() -> Any:
    """Import ManiSkill (registering its environments) or fail with the install line.

    ManiSkill's and SAPIEN's warnings (e.g. "No initial pose set for articulation builder of
    dclaw") are kept off the console: the harness shows progress bars there."""
    os.environ.setdefault("MS_RENDERER_LOG_LEVEL", "error")
    try:
        import mani_skill.envs  # noqa: F401  registers the environments
    except ImportError as exc:
        raise UserError(f"the ManiSkill tasks need the mani_skill package ({exc.msg}): {INSTALL_HINT}") from None
    import logging

    import mani_skill
    from mani_skill.utils.logging_utils import logger

    logger.setLevel(logging.ERROR)
    return mani_skill


def check_vulkan() -> None:
    """Fail with the one-line fix if SAPIEN cannot create a Vulkan render device (it needs one
    to build render materials when a scene loads, even with render_backend='none')."""
    import sapien

    try:
        sapien.render.RenderMaterial(base_color=[1.0, 1.0, 1.0, 1.0])
    except RuntimeError as exc:
        icd = os.environ.get("VK_ICD_FILENAMES") or os.environ.get("VK_DRIVER_FILES")
        icd_note = ""
        if icd and not all(os.path.exists(p) for p in icd.split(os.pathsep) if p):
            icd_note = f"; note VK_ICD_FILENAMES={icd} names a file that does not exist"
        raise UserError(VULKAN_FIX.format(error=str(exc).strip().splitlines()[0], icd=icd_note)) from None


def missing_assets(env_id: str) -> list[str]:
    """ManiSkill asset ids (data sources) that `env_id` needs and that are not downloaded.

    The same test as ManiSkill's `EnvSpec.make`, done before `gym.make` so that ManiSkill never
    reaches its interactive `(y|n)` download prompt."""
    import_maniskill()
    from mani_skill.utils import assets
    from mani_skill.utils.registration import REGISTERED_ENVS

    missing: list[str] = []
    for asset_id in REGISTERED_ENVS[env_id].asset_download_ids or []:
        if asset_id in assets.DATA_GROUPS:
            ids = assets.expand_data_group_into_individual_data_source_ids(asset_id)
        else:
            ids = [asset_id]
        missing += [i for i in ids if not assets.is_data_source_downloaded(i)]
    return missing


def check_assets(env_id: str, task_name: str) -> None:
    """Fail at once, with the download command, if `env_id`'s assets are absent."""
    missing = missing_assets(env_id)
    if missing:
        import mani_skill

        shown = ", ".join(missing[:3]) + (f" and {len(missing) - 3} more" if len(missing) > 3 else "")
        raise UserError(
            f"task {task_name!r} ({env_id}) needs ManiSkill assets that are not downloaded ({shown}; looked in {mani_skill.ASSET_DIR}, set by MS_ASSET_DIR): "
            f"download them with: python -m mani_skill.utils.download_asset {env_id} -y"
        )


def check_maniskill(env_id: str, task_name: str) -> None:
    """Everything a ManiSkill task needs before `gym.make`: the package, a Vulkan device, assets."""
    import_maniskill()
    check_vulkan()
    check_assets(env_id, task_name)


def _to_numpy(value: Any) -> np.ndarray:
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value)


def _unbatch(value: Any) -> np.ndarray:
    """A per-env ManiSkill value (batch of one) as a flat float32 vector."""
    array = _to_numpy(value)
    return array.reshape(array.shape[0], -1)[0].astype(np.float32) if array.ndim else array.reshape(1).astype(np.float32)


def as_bool(value: Any) -> bool:
    """ManiSkill's batch-of-one torch bool tensor (or a plain bool) as a Python bool."""
    return bool(_to_numpy(value).reshape(-1)[0])


def flatten_groups(obs: Mapping[str, Any], groups: tuple[str, ...] = ("agent", "extra")) -> dict[str, np.ndarray]:
    """{group_key: flat float32} for the vector parts of a ManiSkill observation dict, in ManiSkill's order."""
    out: dict[str, np.ndarray] = {}
    for group in groups:
        for key, value in obs.get(group, {}).items():
            if isinstance(value, Mapping):
                for sub, v in value.items():
                    out[f"{group}_{key}_{sub}"] = _unbatch(v)
            else:
                out[f"{group}_{key}"] = _unbatch(value)
    return out


def rgbd_image(sensor_data: Mapping[str, Any], camera: str) -> np.ndarray:
    """(4, H, W) float32: RGB in [0, 1] and depth (ManiSkill gives millimetres) / DEPTH_MAX_M clipped to [0, 1]."""
    cam = sensor_data[camera]
    rgb = _to_numpy(cam["rgb"])[0].astype(np.float32) / 255.0  # H, W, 3
    depth = _to_numpy(cam["depth"])[0].astype(np.float32) / 1000.0 / DEPTH_MAX_M  # H, W, 1
    return np.concatenate([rgb, np.clip(depth, 0.0, 1.0)], axis=-1).transpose(2, 0, 1)


def make_ms_env(
    env_id: str, horizon: int, obs_mode: str, control_mode: str, sim_backend: str, render_backend: str | None, make_kwargs: Mapping[str, Any] | None, num_envs: int = 1
) -> gym.Env:
    """ManiSkill's own environment (`num_envs` scenes; state_dict or rgbd observations at
    IMAGE_SIZE), its TimeLimit at `horizon`. Rendering None: cpu for rgbd, none for state."""
    if render_backend is None:
        render_backend = "cpu" if obs_mode == "rgbd" else "none"
    kwargs = dict(make_kwargs or {})
    if obs_mode == "rgbd":
        kwargs.setdefault("sensor_configs", {"width": IMAGE_SIZE, "height": IMAGE_SIZE})
    if num_envs != 1:
        kwargs["num_envs"] = num_envs
    try:
        return gym.make(
            env_id,
            obs_mode="state_dict" if obs_mode == "state" else "rgbd",
            control_mode=control_mode,
            sim_backend=sim_backend,
            render_backend=render_backend,
            max_episode_steps=horizon,
            **kwargs,
        )
    except RuntimeError as exc:
        if "rendering device" in str(exc):
            raise UserError(VULKAN_FIX.format(error=str(exc).strip().splitlines()[0], icd="")) from None
        raise


class ManiSkillEnv(gym.Env):
    """A ManiSkill task behind the harness's task contract (see module docstring)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        env_id: str,
        horizon: int,
        stage_fn: StageFn,
        num_stages: int,
        obs_mode: str = "state",
        control_mode: str = "pd_ee_delta_pose",
        camera: str = "base_camera",
        sim_backend: str = "cpu",
        render_backend: str | None = None,
        make_kwargs: Mapping[str, Any] | None = None,
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        if obs_mode not in OBS_MODES:
            raise UserError(f"unknown obs_mode {obs_mode!r} (valid: {', '.join(OBS_MODES)})")
        import_maniskill()
        check_vulkan()
        self.env_id = env_id
        self.horizon = int(horizon)
        self.num_stages = int(num_stages)
        self.obs_mode = obs_mode
        self.control_mode = control_mode
        self.camera = camera
        self._stage_fn = stage_fn
        self.ms_env = make_ms_env(env_id, self.horizon, obs_mode, control_mode, sim_backend, render_backend, make_kwargs)
        self.ms = self.ms_env.unwrapped  # the ManiSkill BaseEnv: privileged state for stages and experts
        # ManiSkill resets once while it is constructed and keeps that observation: use it for the
        # layout instead of resetting (and, for rgbd, rendering: ~10 s with lavapipe) again
        raw = getattr(self.ms, "_init_raw_obs", None)
        if raw is None:
            raw, _ = self.ms_env.reset(seed=0)
        parts = self._parts(raw)
        self.obs_keys: tuple[str, ...] = tuple(parts)
        self.obs_key_sizes: tuple[int, ...] = tuple(int(v.size) for v in parts.values())
        self.image_shape: tuple[int, int, int] | None = tuple(parts["image"].shape) if obs_mode == "rgbd" else None  # type: ignore[assignment]
        self.image_offset: int | None = sum(self.obs_key_sizes[:-1]) if obs_mode == "rgbd" else None
        size = sum(self.obs_key_sizes)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        low, high = self.ms_env.action_space.low, self.ms_env.action_space.high
        if not (np.allclose(low, -1.0) and np.allclose(high, 1.0)):
            raise RuntimeError(f"{env_id} {control_mode}: action space is not normalised to [-1, 1] ({low}, {high})")
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=self.ms_env.action_space.shape, dtype=np.float32)
        self._t = 0
        self._raw_obs: Mapping[str, Any] = raw
        self._ms_info: Mapping[str, Any] = self.ms.get_info()

    # -- the gymnasium API ------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self._raw_obs, self._ms_info = self.ms_env.reset(seed=episode_seed)
        self._t = 0
        return self.flatten_obs(self._raw_obs), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        import torch

        command = np.clip(np.asarray(action, dtype=np.float32).reshape(self.action_space.shape), -1.0, 1.0)
        self._raw_obs, reward, _, _, self._ms_info = self.ms_env.step(torch.from_numpy(command[None]))
        self._t += 1
        truncated = self._t >= self.horizon
        return self.flatten_obs(self._raw_obs), float(_to_numpy(reward).reshape(-1)[0]), False, truncated, self._info()

    def close(self) -> None:
        self.ms_env.close()

    # -- what the harness and the experts read -------------------------------------------------

    @property
    def elapsed_steps(self) -> int:
        return self._t

    @property
    def raw_obs(self) -> Mapping[str, Any]:
        """ManiSkill's observation dict of the current step (torch tensors, batch of one)."""
        return self._raw_obs

    @property
    def ms_info(self) -> Mapping[str, Any]:
        """ManiSkill's info dict of the current step (its `evaluate()` results)."""
        return self._ms_info

    def _parts(self, raw: Mapping[str, Any]) -> dict[str, np.ndarray]:
        parts = flatten_groups(raw)
        if self.obs_mode == "rgbd":
            parts["image"] = rgbd_image(raw["sensor_data"], self.camera)
        return parts

    def flatten_obs(self, raw: Mapping[str, Any]) -> np.ndarray:
        return np.concatenate([v.reshape(-1) for v in self._parts(raw).values()]).astype(np.float32, copy=False)

    def get_state(self) -> np.ndarray:
        """ManiSkill's flattened simulator state (`env.get_state()`), as float64."""
        return _to_numpy(self.ms.get_state()).reshape(-1).astype(np.float64)

    def check_success(self) -> bool:
        return as_bool(self._ms_info["success"])

    def stage(self) -> int:
        return int(self._stage_fn(self.ms, self._ms_info))

    def _info(self) -> dict[str, Any]:
        return {"success": self.check_success(), "stage": self.stage()}
