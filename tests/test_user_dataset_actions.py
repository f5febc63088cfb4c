"""A user's `--dataset` whose actions are not finite or leave [-1, 1] is refused in one line
before anything runs (issue #30 item 14, harness/logs/cache.py)."""

from __future__ import annotations

import numpy as np
import pytest

from harness.errors import UserError
from harness.logs.robomimic_hdf5 import write_dataset
from harness.protocol.spec import RunSpec
from harness.runner import preflight

SPEC = RunSpec("bc", "toy_reach", 0, "smoke")  # toy_reach: 4 observation dims, 2 action dims


def _dataset(path, bad_action=None):
    rng = np.random.default_rng(0)
    episodes = []
    for index in range(2):
        actions = rng.uniform(-1, 1, (5, 2)).astype(np.float32)
        actions[0, 0] = 1.0  # the bound itself is a valid action
        if bad_action is not None and index == 1:
            actions[3, 1] = bad_action
        obs = rng.normal(size=(5, 4)).astype(np.float32)
        episodes.append({"obs": obs, "next_obs": obs, "actions": actions, "rewards": np.zeros(5, np.float32), "states": np.zeros((5, 4)), "stages": np.zeros(5, np.int64),
                         "successes": np.zeros(5, bool), "quality": "expert", "reset_seed": index})
    write_dataset(path, episodes, [("object", 2), ("robot0_eef_pos", 2)], {"task": "toy_reach"})  # toy_reach's observation keys
    return path


def test_a_dataset_with_actions_in_range_is_accepted(tmp_path):
    preflight([SPEC], tmp_path / "data", _dataset(tmp_path / "good.hdf5"))


@pytest.mark.parametrize("value, shown", [(np.nan, "nan"), (np.inf, "inf"), (-np.inf, "-inf"), (1e9, "1e+09"), (1.5, "1.5")])
def test_a_dataset_with_a_nonfinite_or_out_of_range_action_is_refused_in_one_line(tmp_path, value, shown):
    path = _dataset(tmp_path / "bad.hdf5", value)
    with pytest.raises(UserError) as refused:
        preflight([SPEC], tmp_path / "data", path)
    message = str(refused.value)
    assert "\n" not in message and str(path) in message
    assert f"episode 1 step 3 has action[1] = {shown}" in message and "[-1, 1]" in message
