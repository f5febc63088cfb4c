"""The robosuite tasks' goal-conditioned views (tasks/robosuite/goals.py): dict spaces, a
vectorised sparse compute_reward, relabelling consistency, and agreement with robosuite's own
success check on held-out offline logs (exact for four tasks; block_stack is a measured proxy)."""

import numpy as np
import pytest

from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.registry import get_task
from tasks.robosuite.goals import GOAL_SPACES, GoalView, _goals, make_goal_view, measure_agreement

# one clean expert episode per task, dataset seed 7 (the measurements in methods/HER.md use seed 0),
# with a horizon that covers the expert's time to success plus some steps of holding it
HELD_OUT_HORIZON = {"lift": 45, "door_open": 90, "block_stack": 75, "pick_place": 130, "nut_assembly": 110}
EXACT = ("lift", "door_open", "pick_place", "nut_assembly")
BLOCK_STACK_MIN_AGREEMENT = 0.95  # per-step agreement of the block_stack proxy (measured 0.99+ on the quick logs)


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    data = tmp_path_factory.mktemp("goal_view_logs")
    out = {}
    for name, horizon in HELD_OUT_HORIZON.items():
        task = get_task(name)
        dataset = load_or_make_logs(task, LogsSpec(name, 1, (("expert", 1.0),), 7, horizon), data)
        env = task.make_env(horizon)
        out[name] = (dataset, env)
    yield out
    for _, env in out.values():
        env.close()


def test_every_robosuite_task_offers_its_goal_view(held_out):
    for name, (_, env) in held_out.items():
        assert isinstance(get_task(name).goal_view(env), GoalView), name
    assert set(GOAL_SPACES) == set(HELD_OUT_HORIZON)
    with pytest.raises(NotImplementedError, match="no goal-conditioned view"):
        make_goal_view("toy_reach", None)


@pytest.mark.parametrize("name", EXACT)
def test_goal_reward_equals_robosuite_success_on_held_out_logs(held_out, name):
    dataset, env = held_out[name]
    row = measure_agreement(name, dataset.trajectories, env)
    assert row["exact"]
    assert row["sim_successes"] > 10, "the held-out episode must reach the goal for the test to mean something"
    assert row["sim_successes"] < row["transitions"]
    # robosuite's observations lag the state its success check reads by one physics substep
    # (2 ms), so a step on which the logged success flips may disagree; every other step agrees
    view = make_goal_view(name, env)
    for t in dataset.trajectories:
        goal = view.goal_success(**_goals(view, t.observations[1:]))
        sim = np.asarray(t.successes[:-1], dtype=bool)
        flips = np.nonzero(np.diff(np.concatenate([[False], sim])))[0]
        assert set(np.nonzero(goal != sim)[0]) <= set(flips), f"{name}: disagrees off the success flips"
    assert row["agreement"] >= 1.0 - len(flips) / row["transitions"]


def test_block_stack_proxy_agrees_above_its_documented_bound(held_out):
    dataset, env = held_out["block_stack"]
    row = measure_agreement("block_stack", dataset.trajectories, env)
    assert not row["exact"]
    assert row["sim_successes"] > 10
    assert row["agreement"] >= BLOCK_STACK_MIN_AGREEMENT, row
    assert row["episode_success_agreement"] == 1.0


@pytest.mark.parametrize("name", list(HELD_OUT_HORIZON))
def test_compute_reward_is_vectorised_and_relabelling_is_consistent(held_out, name):
    dataset, env = held_out[name]
    view = make_goal_view(name, env)
    obs = dataset.trajectories[0].observations
    goals = view.goal_obs(obs)
    dim = view.goals.dim
    assert goals["observation"].shape == obs.shape and goals["achieved_goal"].shape == goals["desired_goal"].shape == (len(obs), dim)
    assert view.observation_space["achieved_goal"].shape == (dim,)
    batch = view.compute_reward(goals["achieved_goal"], goals["desired_goal"], [{}] * len(obs))
    assert batch.shape == (len(obs),) and batch.dtype == np.float32 and set(np.unique(batch)) <= {-1.0, 0.0}
    one = [view.compute_reward(a, d, {}) for a, d in zip(goals["achieved_goal"], goals["desired_goal"], strict=True)]
    np.testing.assert_array_equal(batch, np.array(one))
    # 2-D batches (HER samples [batch, goal]) and a goal relabelled with its own achieved goal
    achieved = goals["achieved_goal"]
    assert np.all(view.compute_reward(achieved, achieved, None) == 0.0)
    rng = np.random.default_rng(0)
    future = achieved[np.minimum(np.arange(len(achieved)) + rng.integers(0, 20, len(achieved)), len(achieved) - 1)]
    np.testing.assert_array_equal(view.compute_reward(achieved, future, None), view.goal_success(achieved, future).astype(np.float32) - 1)


def test_goal_view_steps_with_dict_obs_and_the_sparse_reward(held_out):
    dataset, env = held_out["lift"]
    view = make_goal_view("lift", env)
    traj = dataset.trajectories[0]
    obs, _ = view.reset(seed=traj.reset_seed)
    assert view.observation_space.contains(obs)
    np.testing.assert_allclose(obs["observation"], traj.observations[0], atol=1e-6)
    sim = env.unwrapped.sim_env
    np.testing.assert_allclose(obs["achieved_goal"], [sim.sim.data.body_xpos[sim.cube_body_id][2]], atol=1e-5)
    for action in traj.actions[:40]:
        obs, reward, terminated, truncated, info = view.step(action)
        assert reward == view.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == float(info["goal_success"]) - 1.0
        assert info["goal_success"] == info["success"]
        assert "shaped_reward" in info and not terminated
    assert traj.successes[:40].any()
