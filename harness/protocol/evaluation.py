"""The protocol's evaluator: fixed eval reset seeds, metrics fixed by the harness, not by methods.

Per episode: success_once (info["success"] at any step), success_at_end (at the last step),
return, length, and the highest stage reached. The headline number of a run is the final
evaluation's success_once rate.

The episode end is the protocol's (harness/protocol/episode_end.py): the env's own termination or
truncation, and with the budget's `end_on_success` also the first success step, which the
evaluator applies itself (the env is not stepped after it; its reward gets the budget's
success credit). success_once is the same either way (it is decided by the first success);
success_at_end then equals success_once, and return and length are those of the shorter episode.
"""

from __future__ import annotations

from typing import Protocol

import gymnasium as gym
import numpy as np

from harness.protocol.episode_end import EpisodeEnd
from harness.run_profile import section

HORIZON_ONLY = EpisodeEnd()  # the task contract's episode end: the env's termination or truncation


class Policy(Protocol):
    """What the evaluator drives: a fresh episode starts with reset(); act() is deterministic.

    A policy that conditions on rewards (a Decision Transformer's return-to-go) may also define
    `observe(reward)`: the evaluator calls it after every step with the reward just received.
    A policy that can act for many episodes at once defines `start_episodes(n)` as well
    (harness/protocol/vector_evaluation.py, `BatchPolicy`); the batched evaluator then drives that.
    """

    def reset(self) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...


def run_episode(env: gym.Env, policy: Policy, seed: int, episode_end: EpisodeEnd = HORIZON_ONLY) -> dict[str, float]:
    with section("eval_env"):
        obs, info = env.reset(seed=seed)
    policy.reset()
    success_once = False
    success = False
    total = 0.0
    length = 0
    max_stage = int(info.get("stage", 0))
    while True:
        with section("eval_policy"):
            action = np.clip(np.asarray(policy.act(obs), dtype=np.float32), -1.0, 1.0)
        with section("eval_env"):
            obs, reward, terminated, truncated, info = env.step(action)
        if episode_end.ends(info["success"]):
            reward, terminated = float(reward) + episode_end.credit(length + 1), True
        if hasattr(policy, "observe"):
            policy.observe(float(reward))
        total += float(reward)
        length += 1
        success = bool(info["success"])
        success_once |= success
        max_stage = max(max_stage, int(info["stage"]))
        if terminated or truncated:
            break
    return {"success_once": float(success_once), "success_at_end": float(success), "return": total, "length": float(length), "max_stage": float(max_stage)}


def evaluate(env: gym.Env, policy: Policy, seeds: list[int], episode_end: EpisodeEnd = HORIZON_ONLY) -> dict[str, float]:
    """Mean of each metric over the episodes reset with `seeds` (plus return_std)."""
    return summarise_episodes([run_episode(env, policy, s, episode_end) for s in seeds])


def summarise_episodes(episodes: list[dict[str, float]]) -> dict[str, float]:
    """The evaluation row's metrics from the per-episode ones, in seed order."""
    metrics = {key: float(np.mean([e[key] for e in episodes])) for key in episodes[0]}
    metrics["return_std"] = float(np.std([e["return"] for e in episodes]))
    metrics["episodes"] = float(len(episodes))
    return metrics
