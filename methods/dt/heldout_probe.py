"""The held-out pre-success action error: the diagnostic in train.csv (`heldout_presuccess_mse`)
that shows whether the DT learns the hard phases of a task (reach, grasp, transport, ...), not
just the near-constant steps after success.

`heldout_episodes` successful episodes of the shared offline logs (the last ones in dataset order,
expert episodes first) are withheld from the DT's replay buffer. The probe feeds them to the model
teacher-forced, in consecutive windows of H steps (each step once, with the return-to-go the
episode achieved), and reports the mean (a − clip(μ))² per action dimension over the steps
*before* the episode's first success. A constant predictor of the logs' mean action scores about
the actions' variance there; every DT-family method withholds the same episodes.
"""

from __future__ import annotations

import numpy as np

from harness.dataset import OfflineDataset
from methods.dt.learner import DTLearner
from methods.dt.replay import ReplayBuffer, WindowBatch


def heldout_indices(dataset: OfflineDataset, n: int) -> list[int]:
    """Dataset indices of the `n` withheld episodes: successful ones, expert level first, the last
    ones in dataset order; none if that would leave fewer than one successful episode to train on."""
    successful = [i for i, t in enumerate(dataset.trajectories) if t.success_once and int(np.argmax(t.successes)) > 0]
    if n <= 0 or len(successful) <= n:
        return []
    ranked = sorted(successful, key=lambda i: (dataset.trajectories[i].quality == "expert", i))
    return sorted(ranked[-n:])


class PreSuccessProbe:
    """The withheld episodes as windows, and the mask of their pre-success steps."""

    def __init__(self, dataset: OfflineDataset, indices: list[int], H: int) -> None:
        self.indices = list(indices)
        self.windows: WindowBatch | None = None
        self.step_mask = np.zeros((0, H), dtype=bool)
        if not self.indices:
            return
        buffer = ReplayBuffer(len(self.indices), H)
        for i in self.indices:
            buffer.add(dataset.trajectories[i], offline_index=i)
        ids, masks = [], []
        for pos, i in enumerate(self.indices):
            first_success = int(np.argmax(dataset.trajectories[i].successes))
            for start in range(0, first_success, H):
                ids.append(int(buffer.offsets[pos]) + start)
                masks.append(start + np.arange(H) < first_success)
        self.windows = buffer.windows(np.asarray(ids, dtype=np.int64))
        self.step_mask = np.asarray(masks, dtype=bool) & self.windows.mask

    def __call__(self, learner: DTLearner) -> float:
        """The mean squared pre-success action error now (nan without withheld episodes)."""
        if self.windows is None:
            return float("nan")
        return learner.action_squared_error(self.windows, self.step_mask)
