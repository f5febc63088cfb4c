"""Offline logs in robomimic's HDF5 layout, with a sha256 checksum beside the file.

The checksum file (`<name>.hdf5.sha256`, `sha256sum` format) is written, atomically, before the
data file is renamed into place, so the data never appears without its checksum (a kill in
between leaves a checksum without data: the logs are simply made again).

    data/                       attrs: env_args (JSON), total (transitions), harness_obs_keys (JSON)
      demo_<i>/                 attrs: num_samples, quality, reset_seed; model_file (the episode's
                                MJCF XML) and ep_meta (JSON) where the env provides them, as robomimic
                                stores them for `env.reset_to({"model": model_file, "states": states[0]})`
        obs/<key>               [T, dim] per observation key (robomimic low-dim keys)
        next_obs/<key>          [T, dim]
        actions                 [T, act_dim]
        rewards, dones          [T]
        states                  [T, state_dim]  flattened simulator state (for replay)
        stages, successes       [T]  harness extras: info["stage"], info["success"]
    mask/<filter key>           names of the demos of one quality level (robomimic filter keys)

A robomimic dataset without `stages`/`successes` still loads: successes come from the last
reward (robomimic's sparse convention, reward 1 at success) and stages are all 0. One without
`model_file` also loads (training needs no model; replaying it in a simulator does).
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import h5py
import numpy as np

from harness.dataset import OfflineDataset, Trajectory
from harness.errors import UserError
from harness.records.atomic_files import temporary_sibling, write_text_atomic

REPLAY_ATTRS = ("model_file", "ep_meta")  # per-demo strings robomimic's replay reads
COMPRESS_KEYS_FROM = 4096  # obs keys at least this wide are stored with lzf compression


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def checksum_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def recorded_checksum(path: Path) -> str | None:
    """The sha256 recorded beside `path`; None when there is no checksum file. A checksum file
    that holds no sha256 (empty, truncated, garbage) is a UserError naming it."""
    where = checksum_path(path)
    try:
        text = where.read_bytes().decode("ascii", errors="replace")
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise UserError(f"dataset checksum {where} is unreadable ({exc.strerror}): delete it and the dataset, then rerun") from None
    match = re.match(r"\s*([0-9a-f]{64})\b", text)
    if match is None:
        raise UserError(f"dataset checksum {where} holds no sha256 (empty or damaged): delete it and {path.name}, then rerun (or run harness data --force)")
    return match.group(1)


def write_dataset(
    path: Path,
    episodes: list[dict[str, np.ndarray | str | int]],
    obs_keys: list[tuple[str, int]],
    env_args: dict,
) -> str:
    """Write episodes (dicts with obs, next_obs, actions, rewards, states, stages, successes,
    quality, reset_seed, and optionally model_file, ep_meta: strings stored as demo attributes)
    atomically; write the checksum file; return the sha256."""
    tmp = temporary_sibling(path)
    try:
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            data.attrs["env_args"] = json.dumps(env_args)
            data.attrs["harness_obs_keys"] = json.dumps(obs_keys)
            total = 0
            masks: dict[str, list[str]] = {}
            for i, ep in enumerate(episodes):
                name = f"demo_{i}"
                group = data.create_group(name)
                length = len(ep["actions"])
                total += length
                group.attrs["num_samples"] = length
                group.attrs["quality"] = str(ep["quality"])
                group.attrs["reset_seed"] = int(ep["reset_seed"])
                for attr in REPLAY_ATTRS:
                    if attr in ep:
                        group.attrs[attr] = str(ep[attr])
                for section in ("obs", "next_obs"):
                    sub = group.create_group(section)
                    flat = np.asarray(ep[section], dtype=np.float32)
                    start = 0
                    for key, size in obs_keys:
                        # image keys (rgbd: 65 536 numbers per step) are compressed, ~0.5 MB a step otherwise
                        compression = "lzf" if size >= COMPRESS_KEYS_FROM else None
                        sub.create_dataset(key, data=flat[:, start : start + size], compression=compression)
                        start += size
                group.create_dataset("actions", data=np.asarray(ep["actions"], dtype=np.float32))
                group.create_dataset("rewards", data=np.asarray(ep["rewards"], dtype=np.float32))
                dones = np.zeros(length, dtype=np.int64)
                dones[-1] = 1
                group.create_dataset("dones", data=dones)
                group.create_dataset("states", data=np.asarray(ep["states"], dtype=np.float64))
                group.create_dataset("stages", data=np.asarray(ep["stages"], dtype=np.int64))
                group.create_dataset("successes", data=np.asarray(ep["successes"], dtype=bool))
                masks.setdefault(str(ep["quality"]), []).append(name)
            data.attrs["total"] = total
            mask = f.create_group("mask")
            for level, names in masks.items():
                mask.create_dataset(level, data=np.array(names, dtype="S"))
        digest = file_sha256(tmp)
        write_text_atomic(checksum_path(path), f"{digest}  {path.name}\n")  # first: the data never appears without it
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return digest


def _demo_order(names: list[str]) -> list[str]:
    return sorted(names, key=lambda n: int(n.split("_")[-1]) if n.split("_")[-1].isdigit() else n)


def read_dataset(path: Path, obs_keys: list[str] | None = None, verify: bool = True) -> OfflineDataset:
    """Load (and by default verify against its .sha256 file; a file without one, e.g. a user's
    robomimic dataset, gets its sha256 computed and recorded). Any damage -> one-line UserError."""
    if not path.exists():
        raise UserError(f"dataset {path} does not exist (make it with: harness data --task <task>)")
    digest = ""
    if verify:
        expected = recorded_checksum(path)
        digest = file_sha256(path)
        if expected is not None and digest != expected:
            raise UserError(f"dataset {path} is corrupt (sha256 {digest[:12]}… != recorded {expected[:12]}…): delete it and rerun, or run harness data --force")
    try:
        with h5py.File(path, "r") as f:
            data = f["data"]
            env_args = json.loads(data.attrs.get("env_args", "{}"))
            stored_keys = json.loads(data.attrs["harness_obs_keys"]) if "harness_obs_keys" in data.attrs else None
            keys = obs_keys or ([k for k, _ in stored_keys] if stored_keys else None)
            level_of: dict[str, str] = {}
            if "mask" in f:
                for level in f["mask"]:
                    for name in f["mask"][level][()]:
                        level_of.setdefault(name.decode() if isinstance(name, bytes) else str(name), level)
            trajectories = []
            for name in _demo_order(list(data.keys())):
                group = data[name]
                if keys is None:
                    keys = sorted(group["obs"].keys())
                missing = [k for k in keys if k not in group["obs"]]
                if missing:
                    raise UserError(f"dataset {path}: {name} lacks observation key(s) {missing} (has: {', '.join(group['obs'].keys())})")
                obs = np.concatenate([np.asarray(group["obs"][k], dtype=np.float32).reshape(len(group["actions"]), -1) for k in keys], axis=1)
                rewards = np.asarray(group["rewards"], dtype=np.float32)
                length = len(rewards)
                successes = np.asarray(group["successes"], dtype=bool) if "successes" in group else rewards >= 1.0
                stages = np.asarray(group["stages"], dtype=np.int64) if "stages" in group else np.zeros(length, dtype=np.int64)
                quality = str(group.attrs.get("quality", level_of.get(name, "unknown")))
                trajectories.append(
                    Trajectory(
                        observations=obs,
                        actions=np.asarray(group["actions"], dtype=np.float32),
                        rewards=rewards,
                        stages=stages,
                        successes=successes,
                        quality=quality,
                        reset_seed=int(group.attrs.get("reset_seed", -1)),
                    )
                )
    except UserError:
        raise
    except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:
        raise UserError(f"dataset {path} is unreadable ({type(exc).__name__}: {str(exc).splitlines()[0][:120]}): delete it and rerun") from None
    if not trajectories:
        raise UserError(f"dataset {path} holds no demos under data/")
    return OfflineDataset(
        trajectories=trajectories,
        obs_dim=trajectories[0].observations.shape[1],
        act_dim=trajectories[0].actions.shape[1],
        env_args=env_args,
        path=str(path),
        sha256=digest,
    )
