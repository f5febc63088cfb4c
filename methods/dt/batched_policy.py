"""The DT's batched acting for the harness's batched evaluator: one forward for every active
episode of a lock-step wave, each episode with its own context (last H steps) and return-to-go.

`DTPolicy.start_episodes(n)` returns a `DTEpisodes`; the evaluator calls `act(obs, rows)` with
the observations of the episodes still running (`rows`, indices into 0..n-1) and
`observe(rewards, rows)` after each step. The per-episode arithmetic is that of `DTPolicy.act`
(same float32 context, float64 return-to-go), so each row's input is exactly what the one-by-one
policy would feed. The forward is then exactly the one-by-one forward too, on this CPU build:
torch's CPU matmul gives each row the same bits whatever the batch once a call has >= 4 rows per
episode (a 1-3-row call takes another kernel, whose bits also depend on the row's memory
alignment), so the first ROW_BY_ROW_STEPS steps of an episode (context length 1-3) run one
episode per forward, on inputs copied to their own memory, and every later step runs one
forward for all.
That holds on the AVX2 machines this was measured on; on an AVX-512 Xeon (this project's
machine of 2026-12-20) the batched forward's rows differ from the one-by-one ones by up to 6e-8
from a context of 4 steps on, so there a batched evaluation is equal to a one-by-one one only up to
float32 rounding (and chaotic episodes may then part). tests/test_vector_evaluation.py checks the
first steps bit for bit and the rest to 1e-6; on other hardware (other BLAS kernels, a GPU) they
may differ in the last bits too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from methods.dt.acting import one_intra_op_thread

if TYPE_CHECKING:
    from methods.dt.learner import DTLearner
    from methods.dt.model import DecisionTransformer

ROW_BY_ROW_STEPS = 3  # context lengths 1..3: one forward per episode (the one-by-one kernels)


class DTEpisodes:
    def __init__(self, learner: DTLearner, target: float, horizon: int, n: int, owner: object | None = None, model: DecisionTransformer | None = None) -> None:
        self.learner = learner
        self.owner = owner  # the DTPolicy that started these episodes: counts the rewards fed back
        self.model = model  # None: the learner's own weights
        self.H = learner.shape.context
        length = int(horizon) + 1
        self.states = np.zeros((n, length, learner.shape.obs_dim), dtype=np.float32)
        self.actions = np.zeros((n, length, learner.shape.act_dim), dtype=np.float32)
        self.rtg = np.zeros((n, length), dtype=np.float32)
        self.current_rtg = np.full(n, float(target), dtype=np.float64)
        self.t = np.zeros(n, dtype=np.int64)

    def observe(self, rewards: np.ndarray, rows: np.ndarray) -> None:
        self.current_rtg[rows] -= np.asarray(rewards, dtype=np.float64)
        if self.owner is not None:
            self.owner.rewards_observed += len(rows)

    def act(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        with one_intra_op_thread(), torch.no_grad():
            return self._act(np.asarray(obs, dtype=np.float32), np.asarray(rows, dtype=np.int64))

    def _act(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        t = int(self.t[rows[0]])
        if not np.all(self.t[rows] == t):
            raise ValueError("DTEpisodes.act: the episodes of one call must be at the same step (a lock-step wave)")
        n = self.states.shape[1]
        if t >= n:  # longer than the horizon it was built for: drop the oldest step
            for arr in (self.states, self.actions, self.rtg):
                arr[rows, :-1] = arr[rows, 1:].copy()
        i = min(t, n - 1)
        self.states[rows, i] = self.learner.normalizer(obs)
        self.rtg[rows, i] = self.current_rtg[rows].astype(np.float32)
        self.actions[rows, i] = 0.0
        lo = max(0, i + 1 - self.H)
        dev = self.learner.device
        rtg = torch.as_tensor(self.rtg[rows, lo : i + 1] / self.learner.rtg_scale, device=dev)[:, :, None]
        states = torch.as_tensor(self.states[rows, lo : i + 1], device=dev)
        actions = torch.as_tensor(self.actions[rows, lo : i + 1], device=dev)
        steps = torch.arange(t - (i - lo), t + 1, device=dev)[None].expand(len(rows), -1)
        model = self.learner.model if self.model is None else self.model
        model.eval()
        if i + 1 - lo <= ROW_BY_ROW_STEPS:
            # each episode's inputs in their own memory, as one episode's are: torch's CPU kernels
            # for calls this small give other bits on a row that is not 64-byte aligned
            outs = [model(*(x[j : j + 1].clone() for x in (rtg, states, actions)), steps[j : j + 1]) for j in range(len(rows))]
            mu = torch.cat([o.mu[:, -1] for o in outs])
        else:
            out = model(rtg, states, actions, steps)
            mu = out.mu[:, -1]
        action = mu.clamp(-1.0, 1.0).cpu().numpy().astype(np.float32)
        self.actions[rows, i] = action
        self.t[rows] += 1
        return action
