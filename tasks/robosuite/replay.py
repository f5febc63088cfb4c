"""Replay a robomimic-layout demo in a fresh robosuite env the way robomimic's replay does.

robomimic (`EnvRobosuite.reset_to`, `dataset_states_to_obs.py`, `playback_dataset.py`) makes the env
with `robosuite.make(env_args["env_name"], **env_args["env_kwargs"])`, restores a demo with
`reset()`, `reset_from_xml_string(edit_model_xml(model_file))`, `sim.reset()`,
`sim.set_state_from_flattened(states[0])`, `sim.forward()`, and then steps the recorded actions.
This module does exactly that (robomimic 0.3.0's own env wrapper imports mujoco_py, which
robosuite 1.5 no longer uses), so a test can check that our logs replay from the file alone.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from tasks.robosuite.env import import_robosuite


@dataclass(frozen=True)
class ReplayResult:
    deviations: np.ndarray  # [T] max |replayed state - recorded state| before each action
    successes: np.ndarray  # [T] bool, robosuite's _check_success() after each replayed action

    @property
    def max_deviation(self) -> float:
        return float(self.deviations.max())


def make_env_from_args(env_args: dict[str, Any]) -> Any:
    """A fresh robosuite env from a dataset's `env_args` (robomimic's `EnvUtils.create_env_from_metadata`)."""
    robosuite = import_robosuite()
    return robosuite.make(env_args["env_name"], **env_args["env_kwargs"])


def reset_to(env: Any, model_file: str, state: np.ndarray, ep_meta: str | None = None) -> None:
    """robomimic's `reset_to({"model": model_file, "states": state, "ep_meta": ep_meta})`."""
    if ep_meta is not None:
        env.set_ep_meta(json.loads(ep_meta))
    env.reset()
    env.reset_from_xml_string(env.edit_model_xml(model_file))
    env.sim.reset()
    env.sim.set_state_from_flattened(np.asarray(state, dtype=np.float64))
    env.sim.forward()


def replay_demo(env: Any, model_file: str, states: np.ndarray, actions: np.ndarray, ep_meta: str | None = None) -> ReplayResult:
    """Restore `states[0]` under `model_file` and step `actions`, comparing every recorded state."""
    reset_to(env, model_file, states[0], ep_meta)
    deviations, successes = [], []
    for t, action in enumerate(np.asarray(actions, dtype=np.float64)):
        deviations.append(float(np.max(np.abs(np.asarray(env.sim.get_state().flatten()) - states[t]))))
        env.step(action)
        successes.append(bool(env._check_success()))
    return ReplayResult(np.asarray(deviations), np.asarray(successes, dtype=bool))


def replay_file(path: str) -> dict[str, tuple[float, bool]]:
    """Per demo of a robomimic-layout file: (max state deviation, successes agree)."""
    import h5py

    out: dict[str, tuple[float, bool]] = {}
    with h5py.File(path, "r") as f:
        env = make_env_from_args(json.loads(f["data"].attrs["env_args"]))
        try:
            for name, demo in f["data"].items():
                if "model_file" not in demo.attrs:
                    raise SystemExit(f"{path}: {name} has no model_file attribute (made before logs_version 1?): cannot replay it")
                result = replay_demo(env, demo.attrs["model_file"], demo["states"][()], demo["actions"][()], demo.attrs.get("ep_meta"))
                agree = "successes" not in demo or bool(np.array_equal(result.successes, demo["successes"][()]))
                out[name] = (result.max_deviation, agree)
        finally:
            env.close()
    return out


def main(argv: list[str] | None = None) -> None:
    """`python -m tasks.robosuite.replay FILE.hdf5 [...]`: one line per demo."""
    import sys

    for file in sys.argv[1:] if argv is None else argv:
        for name, (deviation, agree) in replay_file(file).items():
            print(f"{file} {name} max_deviation {deviation:.3g} successes {'agree' if agree else 'DIFFER'}")


if __name__ == "__main__":
    main()
