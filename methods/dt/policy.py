"""The DT acting in an environment: the evaluator's deterministic policy and the online rollout
policy (which explores as methods/dt/exploration.py says), both conditioned on a target return and
keeping the last H steps of context. Either may act with another set of weights than the learner's
(`model`: the evaluation's weight average, methods/dt/weight_average.py).

Return-to-go conditioning: R̂_0 = target; after each step R̂_{t+1} = R̂_t - r_t, fed back with
`observe(reward)`. The rollout loop calls it itself. The harness evaluator calls
`observe(reward)` after each env step where it supports that hook; where it does not, the
return-to-go stays at the target for the whole episode (see methods/README.md). The batched
evaluator drives `start_episodes(n)` instead (methods/dt/batched_policy.py).
"""

from __future__ import annotations

import numpy as np
import torch

from methods.dt.acting import one_intra_op_thread
from methods.dt.batched_policy import DTEpisodes
from methods.dt.exploration import RolloutExploration
from methods.dt.learner import DTLearner
from methods.dt.model import DecisionTransformer


def target_return(best_return: float, multiple: float, max_return: float | None = None) -> float:
    """A `multiple` of the best offline episode return G*: G* + (multiple - 1)·|G*|
    (= multiple·G* for G* > 0; stays meaningful for negative returns), capped at `max_return`, the
    largest return the task can attain over its horizon (TaskInfo.max_return; None: no cap)."""
    target = float(best_return + (multiple - 1.0) * abs(best_return))
    return target if max_return is None else min(target, float(max_return))


class DTPolicy:
    def __init__(self, learner: DTLearner, target: float, horizon: int, exploration: RolloutExploration | None = None, model: DecisionTransformer | None = None) -> None:
        self.learner = learner
        self.target = float(target)
        self.exploration = exploration  # None: the mean action (the evaluation)
        self.model = model  # None: the learner's own weights
        self.H = learner.shape.context
        n = int(horizon) + 1
        self.states = np.zeros((n, learner.shape.obs_dim), dtype=np.float32)
        self.actions = np.zeros((n, learner.shape.act_dim), dtype=np.float32)
        self.rtg = np.zeros(n, dtype=np.float32)
        self.t = 0
        self.rewards_observed = 0
        self.reset()

    def reset(self) -> None:
        self.t = 0
        self.current_rtg = self.target
        if self.exploration is not None:
            self.exploration.start_episode()

    def observe(self, reward: float) -> None:
        """The reward of the action just taken: the next step conditions on R̂ - r."""
        self.current_rtg -= float(reward)
        self.rewards_observed += 1

    def start_episodes(self, n: int) -> DTEpisodes:
        """`n` fresh episodes acted in one forward per step (the harness's batched evaluator)."""
        if self.exploration is not None:
            raise ValueError("a rollout policy acts one episode at a time (its exploration noise has one stream)")
        return DTEpisodes(self.learner, self.target, len(self.states) - 1, n, owner=self, model=self.model)

    def act(self, obs: np.ndarray) -> np.ndarray:
        with one_intra_op_thread(), torch.no_grad():
            return self._act(obs)

    def _act(self, obs: np.ndarray) -> np.ndarray:
        n = len(self.states)
        if self.t >= n:  # longer than the horizon it was built for: drop the oldest step
            for arr in (self.states, self.actions, self.rtg):
                arr[:-1] = arr[1:].copy()
        i = min(self.t, n - 1)
        self.states[i] = self.learner.normalizer(np.asarray(obs, dtype=np.float32)[None])[0]
        self.rtg[i] = self.current_rtg
        self.actions[i] = 0.0
        lo = max(0, i + 1 - self.H)
        dev = self.learner.device
        rtg = torch.as_tensor(self.rtg[lo : i + 1] / self.learner.rtg_scale, device=dev)[None, :, None]
        states = torch.as_tensor(self.states[lo : i + 1], device=dev)[None]
        actions = torch.as_tensor(self.actions[lo : i + 1], device=dev)[None]
        steps = torch.arange(self.t - (i - lo), self.t + 1, device=dev)[None]
        model = self.learner.model if self.model is None else self.model
        model.eval()
        out = model(rtg, states, actions, steps)
        mu, log_std = out.mu[0, -1], out.log_std[0, -1]
        a = mu if self.exploration is None else self.exploration.act(mu, log_std)
        action = a.clamp(-1.0, 1.0).cpu().numpy().astype(np.float32)
        self.actions[i] = action
        self.t += 1
        return action
