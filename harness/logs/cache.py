"""The shared offline logs: made once per (task, budget dataset settings, dataset seed) by the
task's scripted expert under the budget's quality mix, cached, and reused by every method.

They are recorded to the horizon whatever the budget's `end_on_success` (not part of LogsSpec
nor of the file name): one cached file serves both settings, and a run with `end_on_success`
cuts the trajectories it loads after their first success (harness/protocol/episode_end.py)."""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.console.progress import progress_bar
from harness.dataset import OfflineDataset
from harness.errors import UserError
from harness.logs.robomimic_hdf5 import checksum_path, read_dataset, recorded_checksum, write_dataset
from harness.protocol.budget import Budget
from harness.protocol.quality_levels import EARLY_STOP_VERSION, NOISE_SIGMA, Corruptor, allocate_levels
from harness.records.atomic_files import remove_stale_temporaries
from harness.records.writable import check_writable
from harness.task_api import Task

DATASET_RESET_SEED_BASE = 10_000_000  # dataset episode i of dataset seed d resets with base + 100000 d + i


def default_data_dir() -> Path:
    return Path(os.environ.get("HARNESS_DATA_DIR", "data"))


@dataclass(frozen=True)
class LogsSpec:
    task: str
    episodes: int
    mix: tuple[tuple[str, float], ...]
    seed: int
    horizon: int
    noise_scale: float = 1.0  # the task's action_noise_scale (multiplies the noisy level's sigma)
    logs_version: int = 0  # the task's logs_version (its env behaviour when the logs were made)

    @classmethod
    def from_budget(cls, task: Task, budget: Budget, episodes: int | None = None, seed: int | None = None) -> LogsSpec:
        budget = budget.for_task(task)  # the task's calibration of the profile (a no-op when applied already)
        return cls(
            task=task.name,
            episodes=int(episodes if episodes is not None else budget.dataset_episodes),
            mix=tuple(sorted(budget.dataset_mix.items())),
            seed=int(seed if seed is not None else budget.dataset_seed),
            horizon=budget.horizon_for(task.name, task.default_horizon),
            noise_scale=float(task.action_noise_scale),
            logs_version=int(task.logs_version),
        )

    def file_name(self) -> str:
        # the noise scale joins the hash only when it is not 1 (older caches kept their names);
        # a mix with early_stop carries the version of that level (the stage-triggered near-miss
        # replaced the horizon-fraction stop, so logs made before must not be reused)
        key: Any = self.mix if self.noise_scale == 1.0 else [self.mix, {"noise_scale": self.noise_scale}]
        if any(level == "early_stop" for level, _ in self.mix):
            key = [key, {"early_stop": EARLY_STOP_VERSION}]
        if self.logs_version:  # e.g. robosuite's logs since they replay from model_file + states[0]
            key = [key, {"logs_version": self.logs_version}]
        mix_hash = hashlib.sha256(json.dumps(key).encode()).hexdigest()[:8]
        return f"{self.task}-ep{self.episodes}-h{self.horizon}-seed{self.seed}-mix{mix_hash}.hdf5"

    def path(self, data_dir: Path) -> Path:
        return data_dir / self.task / self.file_name()


def generate_logs(task: Task, spec: LogsSpec, path: Path) -> str:
    """Roll the corrupted expert out and write the HDF5 file (atomically). Returns its sha256."""
    env = task.make_env(spec.horizon)
    expert = task.make_expert()
    levels = allocate_levels(dict(spec.mix), spec.episodes, np.random.default_rng(spec.seed))
    obs_keys = list(zip(getattr(env.unwrapped, "obs_keys", ("flat",)), getattr(env.unwrapped, "obs_key_sizes", (env.observation_space.shape[0],)), strict=True))
    episodes = []
    with progress_bar() as progress:
        bar = progress.add_task(f"offline logs {task.name}", total=spec.episodes * spec.horizon, info="")
        successes = 0
        for i, level in enumerate(levels):
            reset_seed = DATASET_RESET_SEED_BASE + 100_000 * spec.seed + i
            rng = np.random.default_rng([spec.seed, i])
            obs, info = env.reset(seed=reset_seed)
            replay = replay_attrs(env)  # the episode's model, read before any step
            expert.reset(env, rng)
            corruptor = Corruptor(level, rng, spec.horizon, noise_sigma=NOISE_SIGMA * spec.noise_scale, n_stages=len(task.stage_names))
            stage = 0  # before the first step (ManiSkill's reset info reports stage 1, a stale grasp flag, after the first episode)
            record: dict[str, list] = {k: [] for k in ("obs", "next_obs", "actions", "rewards", "states", "stages", "successes")}
            for t in range(spec.horizon):
                state = env.unwrapped.get_state()
                action = corruptor.act(expert.act(obs, env), t, stage)
                next_obs, reward, terminated, truncated, info = env.step(action)
                for key, value in (("obs", obs), ("next_obs", next_obs), ("actions", action), ("rewards", reward), ("states", state), ("stages", info["stage"]), ("successes", info["success"])):
                    record[key].append(value)
                obs, stage = next_obs, int(info["stage"])
                progress.advance(bar)
                if terminated or truncated or corruptor.finished:
                    break
            progress.advance(bar, spec.horizon - len(record["actions"]))
            successes += bool(np.any(record["successes"]))
            progress.update(bar, info=f"episode {i + 1}/{spec.episodes} ({level}), successes {successes}")
            episodes.append({k: np.asarray(v) for k, v in record.items()} | {"quality": level, "reset_seed": reset_seed} | replay)
    env.close()
    env_args = task.env_args(spec.horizon) | {"harness_logs": {"episodes": spec.episodes, "mix": dict(spec.mix), "seed": spec.seed, "noise_sigma": NOISE_SIGMA * spec.noise_scale, "early_stop": EARLY_STOP_VERSION}}
    return write_dataset(path, episodes, obs_keys, env_args)


def replay_attrs(env: Any) -> dict[str, str]:
    """What robomimic stores per demo to replay it (`model_file`, `ep_meta`), from an env that
    offers `replay_attrs()` (the robosuite adapter); nothing for the others."""
    provider = getattr(env.unwrapped, "replay_attrs", None)
    return dict(provider()) if callable(provider) else {}


def has_valid_checksum(path: Path) -> bool:
    """The data file is there with a usable checksum file beside it (what `write_dataset` leaves)."""
    try:
        return path.is_file() and recorded_checksum(path) is not None
    except UserError:
        return False


@contextmanager
def logs_lock(path: Path) -> Iterator[bool]:
    """Held by whoever makes the logs at `path` (`<name>.lock` beside it), so two runs that need
    the same logs make them once. Yields False, holding nothing, when the folder cannot be
    written (a read-only shared cache can still be read)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle = path.with_name(path.name + ".lock").open("a")
    except OSError:
        yield False
        return
    with handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield True
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def load_or_make_logs(task: Task, spec: LogsSpec, data_dir: Path | None = None, force: bool = False) -> OfflineDataset:
    """The cached logs for `spec`, generated first (with progress) if absent, if their checksum
    is missing or damaged (a writer killed before it finished; the logs are deterministic, so
    they are made again rather than used unchecked), or if `force`."""
    path = spec.path(data_dir or default_data_dir())
    with logs_lock(path) as locked:
        if locked:
            remove_stale_temporaries(path)
            remove_stale_temporaries(checksum_path(path))
        if force or not has_valid_checksum(path):
            check_writable(path.parent, "--data-dir")  # before the rollouts, not after them
            generate_logs(task, spec, path)
    return read_dataset(path)


def load_user_logs(path: Path, expected_obs_dim: int, expected_act_dim: int, obs_keys: list[str] | None = None) -> OfflineDataset:
    """A user's own robomimic-layout dataset in place of the generated logs."""
    dataset = read_dataset(path, obs_keys=obs_keys)
    if dataset.obs_dim != expected_obs_dim or dataset.act_dim != expected_act_dim:
        raise UserError(
            f"dataset {path}: obs/act dims {dataset.obs_dim}/{dataset.act_dim} do not match the task's {expected_obs_dim}/{expected_act_dim}"
        )
    check_actions_in_range(path, dataset)
    return dataset


def check_actions_in_range(path: Path, dataset: OfflineDataset) -> None:
    """A task's actions are finite and in [-1, 1] (the Box every task declares): a user's
    dataset with NaN, inf or |a| > 1 would train a method on actions it can never take."""
    for index, trajectory in enumerate(dataset.trajectories):
        actions = np.asarray(trajectory.actions, dtype=np.float64)
        bad = ~np.isfinite(actions) | (np.abs(actions) > 1.0)
        if bad.any():
            step, dim = (int(i) for i in np.argwhere(bad)[0])
            raise UserError(
                f"dataset {path}: episode {index} step {step} has action[{dim}] = {float(actions[step, dim]):g} "
                f"({int(bad.sum())} bad value(s) in all); actions must be finite and in [-1, 1]"
            )
