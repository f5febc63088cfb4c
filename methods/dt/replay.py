"""The replay buffer D of whole trajectories and its windows w_{t:H}.

D holds trajectories (the offline logs first, then online rollouts), FIFO by trajectory with a
capacity in trajectories. Each trajectory keeps its hindsight return-to-go, recomputed from the
rewards it actually achieved: R̂_t = Σ_{t' >= t} r_t'.

Windows: one window per (trajectory, start step) pair, for every start t in [0, T-1]; the
window covers steps t .. min(t+H, T)-1 and is right-padded to H steps (mask False on the pad).
So |D| (the number of windows) equals the number of transitions in the buffer, and a window's
global id is the flat index of its first transition in the concatenated buffer. Ids shift when
old trajectories are evicted; a stable reference to a window is (trajectory uid, start), and
uids are consecutive integers in FIFO order, so uid -> position is uid - first_uid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from harness.dataset import OfflineDataset, Trajectory


def hindsight_rtg(rewards: np.ndarray) -> np.ndarray:
    """R̂_t = Σ_{t' >= t} r_t' (undiscounted, as DT), from the rewards the trajectory achieved."""
    r = np.asarray(rewards, dtype=np.float64)
    return np.cumsum(r[::-1])[::-1].astype(np.float32)


@dataclass
class WindowBatch:
    """Windows gathered from the buffer as numpy arrays, right-padded to H steps."""

    ids: np.ndarray  # [B] global window ids
    observations: np.ndarray  # [B, H, obs] raw observations (0 on padding)
    actions: np.ndarray  # [B, H, act] (0 on padding)
    rewards: np.ndarray  # [B, H] (0 on padding)
    rtg: np.ndarray  # [B, H] hindsight return-to-go, unscaled (0 on padding)
    timesteps: np.ndarray  # [B, H] absolute step index in the trajectory
    stages: np.ndarray  # [B, H] info["stage"] after each step (-1 on padding)
    mask: np.ndarray  # [B, H] bool, True on valid steps

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    @property
    def lengths(self) -> np.ndarray:
        return self.mask.sum(1)

    @property
    def last_stage(self) -> np.ndarray:
        """φ(w): the stage label of the window's last valid step."""
        return self.stages[np.arange(len(self)), self.lengths - 1]

    def subset(self, rows: np.ndarray) -> WindowBatch:
        return WindowBatch(*(getattr(self, f)[rows] for f in ("ids", "observations", "actions", "rewards", "rtg", "timesteps", "stages", "mask")))


@dataclass
class TorchWindows:
    """Model inputs of a WindowBatch: normalised states, scaled return-to-go, on a device."""

    rtg: torch.Tensor  # [B, H, 1]
    states: torch.Tensor  # [B, H, obs]
    actions: torch.Tensor  # [B, H, act]
    timesteps: torch.Tensor  # [B, H]
    mask: torch.Tensor  # [B, H] bool

    def rows(self, lo: int, hi: int) -> TorchWindows:
        return TorchWindows(self.rtg[lo:hi], self.states[lo:hi], self.actions[lo:hi], self.timesteps[lo:hi], self.mask[lo:hi])

    def __len__(self) -> int:
        return int(self.mask.shape[0])


@dataclass
class BufferChange:
    """What one `add` did: the trajectories and windows it evicted from the front and appended."""

    evicted_trajectories: int = 0
    evicted_windows: int = 0
    added_windows: int = 0


@dataclass
class _Entry:
    uid: int
    trajectory: Trajectory
    rtg: np.ndarray
    offline_index: int = -1  # index into the offline dataset, or -1 for an online rollout


@dataclass
class ReplayBuffer:
    capacity: int  # in trajectories
    H: int
    entries: list[_Entry] = field(default_factory=list)
    next_uid: int = 0

    def __post_init__(self) -> None:
        if self.capacity < 1:
            raise ValueError(f"buffer capacity must be >= 1 trajectory, got {self.capacity}")
        self._flat: dict[str, np.ndarray] | None = None

    # contents
    def add(self, trajectory: Trajectory, offline_index: int = -1) -> BufferChange:
        if len(trajectory) == 0:
            return BufferChange()
        self.entries.append(_Entry(self.next_uid, trajectory, hindsight_rtg(trajectory.rewards), offline_index))
        self.next_uid += 1
        change = BufferChange(added_windows=len(trajectory))
        while len(self.entries) > self.capacity:
            old = self.entries.pop(0)
            change.evicted_trajectories += 1
            change.evicted_windows += len(old.trajectory)
        self._flat = None
        return change

    @property
    def first_uid(self) -> int:
        return self.entries[0].uid if self.entries else self.next_uid

    @property
    def n_trajectories(self) -> int:
        return len(self.entries)

    @property
    def n_windows(self) -> int:
        return int(self.offsets[-1])

    @property
    def offsets(self) -> np.ndarray:
        return self.flat["offsets"]

    @property
    def flat(self) -> dict[str, np.ndarray]:
        """The buffer's transitions concatenated in FIFO order (rebuilt after each add)."""
        if self._flat is None:
            trajs = [e.trajectory for e in self.entries]
            lengths = np.array([len(t) for t in trajs], dtype=np.int64)
            offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
            if not trajs:
                raise ValueError("the replay buffer is empty")
            self._flat = {
                "offsets": offsets,
                "observations": np.concatenate([t.observations for t in trajs]).astype(np.float32),
                "actions": np.concatenate([t.actions for t in trajs]).astype(np.float32),
                "rewards": np.concatenate([t.rewards for t in trajs]).astype(np.float32),
                "stages": np.concatenate([t.stages for t in trajs]).astype(np.int64),
                "rtg": np.concatenate([e.rtg for e in self.entries]).astype(np.float32),
                "traj_of": np.repeat(np.arange(len(trajs)), lengths),
                "online_windows": np.flatnonzero(np.repeat([e.offline_index < 0 for e in self.entries], lengths)),
            }
        return self._flat

    @property
    def online_window_ids(self) -> np.ndarray:
        """Global ids of the windows that start in an online rollout (not in the offline logs)."""
        return self.flat["online_windows"]

    def is_online(self, ids: np.ndarray) -> np.ndarray:
        """[n] bool: whether each global window id starts in an online rollout."""
        return np.isin(np.asarray(ids, dtype=np.int64), self.online_window_ids)

    # window ids
    def locate(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Global window ids -> (buffer position of the trajectory, start step)."""
        ids = np.asarray(ids, dtype=np.int64)
        pos = self.flat["traj_of"][ids]
        return pos, ids - self.offsets[pos]

    def refs(self, ids: np.ndarray) -> np.ndarray:
        """Stable references [n, 2] = (trajectory uid, start) of global window ids."""
        pos, start = self.locate(ids)
        return np.stack([pos + self.first_uid, start], axis=1).astype(np.int64)

    def ids_of(self, refs: np.ndarray) -> np.ndarray:
        """Global ids of references still in the buffer (evicted ones are dropped)."""
        refs = np.asarray(refs, dtype=np.int64).reshape(-1, 2)
        pos = refs[:, 0] - self.first_uid
        keep = pos >= 0
        return self.offsets[pos[keep]] + refs[keep, 1]

    def windows(self, ids: np.ndarray) -> WindowBatch:
        flat = self.flat
        ids = np.asarray(ids, dtype=np.int64)
        pos = flat["traj_of"][ids]
        start, end = ids - self.offsets[pos], self.offsets[pos + 1]
        steps = ids[:, None] + np.arange(self.H)[None, :]
        mask = steps < end[:, None]
        idx = np.where(mask, steps, ids[:, None])
        zero = ~mask
        obs = flat["observations"][idx]
        obs[zero] = 0.0
        act = flat["actions"][idx]
        act[zero] = 0.0
        rew = np.where(mask, flat["rewards"][idx], 0.0).astype(np.float32)
        rtg = np.where(mask, flat["rtg"][idx], 0.0).astype(np.float32)
        stages = np.where(mask, flat["stages"][idx], -1)
        timesteps = start[:, None] + np.arange(self.H)[None, :]
        return WindowBatch(ids, obs, act, rew, rtg, timesteps, stages, mask)

    # checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Offline trajectories by their dataset index, online ones in full."""
        return {
            "capacity": self.capacity,
            "H": self.H,
            "next_uid": self.next_uid,
            "entries": [(e.uid, e.offline_index, None if e.offline_index >= 0 else e.trajectory) for e in self.entries],
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any], dataset: OfflineDataset) -> ReplayBuffer:
        buffer = cls(int(state["capacity"]), int(state["H"]))
        buffer.next_uid = int(state["next_uid"])
        for uid, offline_index, traj in state["entries"]:
            t = dataset.trajectories[offline_index] if offline_index >= 0 else traj
            buffer.entries.append(_Entry(int(uid), t, hindsight_rtg(t.rewards), int(offline_index)))
        return buffer


def to_torch(batch: WindowBatch, obs_mean: np.ndarray, obs_std: np.ndarray, rtg_scale: float, device: str) -> TorchWindows:
    """Normalise states (0 stays on padding), scale return-to-go, move to `device`."""
    states = np.where(batch.mask[..., None], (batch.observations - obs_mean) / obs_std, 0.0).astype(np.float32)
    return TorchWindows(
        rtg=torch.as_tensor((batch.rtg / rtg_scale)[..., None], dtype=torch.float32, device=device),
        states=torch.as_tensor(states, device=device),
        actions=torch.as_tensor(batch.actions, dtype=torch.float32, device=device),
        timesteps=torch.as_tensor(batch.timesteps, dtype=torch.int64, device=device),
        mask=torch.as_tensor(batch.mask, device=device),
    )
