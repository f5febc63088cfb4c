"""What both DT policies share when they act (the one-by-one DTPolicy, methods/dt/policy.py, and
the batched DTEpisodes, methods/dt/batched_policy.py): acting runs on one intra-op thread; and the
one episode loop that the online rollouts (methods/dt/training.py) and `harness bench exploration`
both play."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch

from harness.dataset import Trajectory
from harness.run_profile import section


@contextmanager
def one_intra_op_thread() -> Iterator[None]:
    """A single-step forward is far too small for intra-op threads: on a busy 2-core machine two
    threads make it 10-50x slower (OpenMP waits), so acting runs on one and restores the count."""
    threads = torch.get_num_threads()
    if threads > 1:
        torch.set_num_threads(1)
    try:
        yield
    finally:
        if threads > 1:
            torch.set_num_threads(threads)


def play_episode(env: Any, policy: Any, keep_going: Callable[[], bool] = lambda: True, reset_seed: int | None = None) -> Trajectory:
    """One episode of `policy` (reset, then act / observe(reward) each step) in `env`, to its end or
    until `keep_going()` is false before a step (an online budget running out), as an online Trajectory."""
    obs, _ = env.reset() if reset_seed is None else env.reset(seed=reset_seed)
    policy.reset()
    record: dict[str, list] = {k: [] for k in ("observations", "actions", "rewards", "stages", "successes")}
    done = False
    while not done and keep_going():
        with section("online_acting"):
            action = policy.act(obs)
        next_obs, reward, terminated, truncated, step_info = env.step(action)
        policy.observe(reward)
        for key, value in (("observations", obs), ("actions", action), ("rewards", reward), ("stages", step_info["stage"]), ("successes", step_info["success"])):
            record[key].append(value)
        obs, done = next_obs, terminated or truncated
    return Trajectory(
        observations=np.asarray(record["observations"], dtype=np.float32),
        actions=np.asarray(record["actions"], dtype=np.float32),
        rewards=np.asarray(record["rewards"], dtype=np.float32),
        stages=np.asarray(record["stages"], dtype=np.int64),
        successes=np.asarray(record["successes"], dtype=bool),
        quality="online",
    )
