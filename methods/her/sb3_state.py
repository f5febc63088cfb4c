"""SB3's SAC and its replay buffer as plain data, so that their checkpoint files load with
`weights_only=True` like every other record (harness/records/checkpoint_file.py).

SB3's own `save` / `save_replay_buffer` pickle the model (cloudpickle: classes, schedules,
spaces) and the buffer, and loading them runs whatever the files name. Here a checkpoint holds
only what training changes: the networks' and optimisers' state dicts and `log_ent_coef`
(`get_parameters`), SB3's counters, last observation and episode buffers, the action space's RNG
state, and every array and counter of the replay buffer (HER's episode bounds, SynthER's
synthetic store). A resume builds the model fresh with the run's own arguments (as a new run
does) and puts that state back, which continues exactly where the saved model stood.
"""

from __future__ import annotations

from collections import deque
from dataclasses import is_dataclass
from typing import Any

import numpy as np
import torch

from harness.records.checkpoint_file import CHECKPOINT_TYPES

# what SB3's training loop changes on the model itself (the rest is the run's fixed arguments)
COUNTERS = ("num_timesteps", "_total_timesteps", "_num_timesteps_at_start", "_n_updates", "_episode_num", "_current_progress_remaining", "_last_obs", "_last_episode_starts", "_last_original_obs")
EPISODE_BUFFERS = ("ep_info_buffer", "ep_success_buffer")


def model_state(model: Any) -> dict[str, Any]:
    _, variables = model._get_torch_save_params()
    return {
        "parameters": model.get_parameters(),
        "variables": {name: getattr(model, name).detach().clone() for name in variables},
        "counters": {name: getattr(model, name) for name in COUNTERS},
        "episodes": {name: list(getattr(model, name) or []) for name in EPISODE_BUFFERS},
        "action_space_rng": _rng_state(model.action_space),
    }


def restore_model_state(model: Any, state: dict[str, Any]) -> None:
    model.set_parameters(state["parameters"], exact_match=True, device=model.device)
    for name, value in state["variables"].items():
        getattr(model, name).data.copy_(value.to(model.device))
    for name, value in state["counters"].items():
        setattr(model, name, value)
    for name, items in state["episodes"].items():
        setattr(model, name, deque(items, maxlen=model._stats_window_size))
    if state["action_space_rng"] is not None:
        model.action_space.np_random.bit_generator.state = state["action_space_rng"]


def buffer_state(buffer: Any) -> dict[str, Any]:
    """Every data attribute of the buffer (arrays, dicts of arrays, counters, allow-listed
    dataclasses such as SynthER's store); spaces, the device and HER's env are the run's own."""
    return {name: value for name, value in vars(buffer).items() if _is_data(value)}


def restore_buffer_state(buffer: Any, state: dict[str, Any]) -> None:
    for name, value in state.items():
        setattr(buffer, name, value)


def _rng_state(space: Any) -> dict[str, Any] | None:
    rng = getattr(space, "_np_random", None)
    return None if rng is None else rng.bit_generator.state


def _is_data(value: Any) -> bool:
    """Plain data a checkpoint may hold. Not object arrays: HER's `infos` (empty dicts, filled only
    with copy_info_dict, which these runs leave off) stay as the fresh buffer made them."""
    if isinstance(value, np.ndarray):
        return value.dtype != object
    if value is None or isinstance(value, (bool, int, float, str, np.generic, torch.Tensor)):
        return True
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_data(v) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return all(_is_data(v) for v in value)
    return is_dataclass(value) and type(value) in CHECKPOINT_TYPES
