"""MAPLE (methods/maple/): the primitives on lift, parameter clipping, the affordance score, the
low-level step accounting with the budget cutting a primitive, the hybrid-SAC losses on a toy
discrete-continuous problem, the pre-flight refusal of a task without a primitive view, and the
primitive views of the five robosuite tasks. The end-to-end smoke runs and the kill -9 resume are
in tests/test_methods_smoke.py and tests/test_method_contract.py."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.method_api import TaskInfo, TrainContext
from harness.protocol.budget import Budget
from harness.protocol.spec import RunSpec
from harness.records.store import RunStore
from harness.registry import get_task
from methods.maple.affordance import affordance_score
from methods.maple.hybrid_sac import Batch, HybridSAC
from methods.maple.primitives import MAX_STEPS, PRIMITIVES, PUSH_RANGE, REACHED, PrimitiveLibrary, to_workspace
from methods.maple.training import MapleRun
from tests.toy_task import ToyReachTask, toy_primitive_view

ROBOSUITE = ("lift", "block_stack", "nut_assembly", "door_open", "pick_place")


@pytest.fixture(autouse=True)
def _one_torch_thread(monkeypatch):
    """Tiny networks: one thread, as every run uses (HARNESS_TORCH_THREADS), and no thread contention."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def lift():
    task = get_task("lift")
    env = task.make_env(1000)
    env.reset(seed=0)
    yield env, task.primitive_view(env)
    env.close()


def _params_for(view, point: np.ndarray, dim: int) -> np.ndarray:
    p = np.zeros(dim)
    p[:3] = 2 * (point - view.workspace_low) / (view.workspace_high - view.workspace_low) - 1
    return p


def _execute(env, run, obs):
    steps = 0
    while (action := run.next_action(obs)) is not None:
        obs, *_ = env.step(action)
        steps += 1
    return obs, steps


@pytest.mark.parametrize("name", ["reach", "grasp", "push"])
def test_each_positional_primitive_reaches_its_target_on_lift_from_several_starts(lift, name):
    env, view = lift
    library = PrimitiveLibrary(view)
    rng = np.random.default_rng(1)
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        for _ in range(2):  # the second start is wherever the first target left the arm
            p = rng.uniform(-0.6, 0.6, library.param_dim)  # a target the cap allows from anywhere in the box
            target = to_workspace(view, p[:3])
            if name == "push":
                target = np.clip(target + p[4:7] * PUSH_RANGE, view.workspace_low, view.workspace_high)
            obs, steps = _execute(env, library.start(name, p, obs, -1.0), obs)
            assert 1 <= steps <= MAX_STEPS[name]
            assert np.linalg.norm(obs[view.eef_pos] - target) < REACHED + 0.005, (name, seed)


def test_grasp_aimed_at_the_cube_holds_it_and_release_opens(lift):
    env, view = lift
    library = PrimitiveLibrary(view)
    held = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        sim = env.unwrapped.sim_env
        p = _params_for(view, view.keypoints()["grasp"][0], library.param_dim)
        obs, _ = _execute(env, library.start("grasp", p, obs, -1.0), obs)
        held += bool(sim._check_grasp(gripper=sim.robots[0].gripper, object_geoms=sim.cube))
        closed = obs[view.eef_pos.stop + 4] - obs[view.eef_pos.stop + 5]
        obs, steps = _execute(env, library.start("release", p, obs, 1.0), obs)
        assert steps == MAX_STEPS["release"]
        assert obs[view.eef_pos.stop + 4] - obs[view.eef_pos.stop + 5] > closed + 0.01
    assert held >= 2  # the yaw parameter 0 is not matched to the cube's yaw: one start may miss


def test_atomic_is_one_low_level_step_of_its_parameters(lift):
    env, view = lift
    library = PrimitiveLibrary(view)
    obs, _ = env.reset(seed=0)
    run = library.start("atomic", np.array([0.5, -0.25, 0.1, 0.0, 1.0, 0.0, 0.0]), obs, -1.0)
    action = run.next_action(obs)
    assert np.allclose(action[:3], [0.5, -0.25, 0.1]) and action[6] == 1.0 and run.gripper == 1.0
    assert run.next_action(obs) is None


def test_parameters_outside_the_box_are_clipped(lift):
    _, view = lift
    assert np.allclose(to_workspace(view, np.full(3, 7.0)), view.workspace_high)
    assert np.allclose(to_workspace(view, np.full(3, -7.0)), view.workspace_low)
    assert np.allclose(to_workspace(view, np.zeros(3)), (view.workspace_low + view.workspace_high) / 2)
    env, _ = lift
    obs, _ = env.reset(seed=0)
    run = PrimitiveLibrary(view).start("reach", np.array([5.0, -5.0, 5.0, 0, 0, 0, 0]), obs, -1.0)
    assert np.allclose(run.waypoints[-1].target, [view.workspace_high[0], view.workspace_low[1], view.workspace_high[2]])


def test_the_affordance_score_is_one_at_a_keypoint_and_decays_with_distance():
    keypoints, box = np.array([[0.1, 0.2, 0.9], [0.5, 0.5, 0.5]]), np.full(3, 0.03)
    assert affordance_score(keypoints[0], keypoints, box) == 1.0
    assert affordance_score(keypoints[0] + [0.029, -0.029, 0.029], keypoints, box) == 1.0  # inside the box
    scores = [affordance_score(keypoints[0] + [0.03 + d, 0, 0], keypoints, box) for d in (0.01, 0.05, 0.1, 0.3)]
    assert all(a > b for a, b in zip(scores, scores[1:], strict=False))
    assert scores[0] == pytest.approx(1 - math.tanh(0.1)) and scores[-1] < 0.01
    assert affordance_score(None, keypoints, box) == 1.0 and affordance_score(keypoints[0], None, box) == 1.0


def _toy_ctx(tmp_path, online_steps: int, horizon: int, overrides: dict | None = None, wrap=lambda env: env) -> TrainContext:
    """A TrainContext on the toy task with a budget of our own (37 steps: not a multiple of anything)."""
    from harness.method_config import resolve_config

    task = ToyReachTask()
    budget = Budget("smoke", 2, {"expert": 1.0}, 0, 10, online_steps, online_steps, 1, horizon=horizon)
    dataset = load_or_make_logs(task, LogsSpec("toy_reach", 2, (("expert", 1.0),), 0, horizon), tmp_path / "data")
    spec = RunSpec("maple", "toy_reach", 0, "smoke")
    folder = RunStore(tmp_path / "results").folder(spec)
    folder.path.mkdir(parents=True)
    info = TaskInfo("toy_reach", "toy", task.stage_names, horizon, dataset.obs_dim, dataset.act_dim)
    config = resolve_config("maple", "toy_reach", "smoke", overrides or {})
    return TrainContext(spec, config, budget, info, dataset, folder, lambda: wrap(task.make_env(horizon)), lambda: wrap(task.make_env(horizon)), primitive_view=lambda env: toy_primitive_view(None, env))


def test_env_steps_are_low_level_steps_and_the_budget_cuts_a_primitive(tmp_path):
    torch.manual_seed(0)
    ctx = _toy_ctx(tmp_path, online_steps=37, horizon=60)
    MapleRun(ctx).train(None)
    assert ctx.env_steps == 37
    train = pd.read_csv(ctx.folder.csv("train"))
    online = train[train["phase"] == "online"]
    assert len(online) == 1 and int(online["primitive_steps"].sum()) == 37
    assert int(online["primitives"].iloc[0]) < 37  # primitives longer than one step spent several env steps
    ctx.close()


def test_the_budget_cut_is_recorded_when_it_stops_a_primitive(tmp_path):
    """Ask for steps until a run's last primitive is one the budget stopped (a reach of a far
    target takes more than one step, so some budget must end inside one)."""
    cuts = []
    for budget in (5, 6, 7, 8, 9):
        torch.manual_seed(budget)
        ctx = _toy_ctx(tmp_path / str(budget), online_steps=budget, horizon=60)
        MapleRun(ctx).train(None)
        online = pd.read_csv(ctx.folder.csv("train")).query("phase == 'online'")
        assert ctx.env_steps == budget == int(online["primitive_steps"].sum())
        cuts.append(int(online["budget_cut"].iloc[-1]))
        ctx.close()
    assert any(cuts)


class _OnePerStep(gym.Wrapper):
    """The toy task paying exactly 1 every low-level step."""

    def step(self, action):
        obs, _, terminated, truncated, info = self.env.step(action)
        return obs, 1.0, terminated, truncated, info


@pytest.mark.parametrize("primitive_reward", ["last", "sum"])
def test_a_primitives_task_reward_is_its_last_steps_or_the_sum_over_its_steps(tmp_path, primitive_reward):
    """With 1 paid per low-level step and no affordance penalty, the online replay's rewards add up
    to the primitives taken (last) or to the env steps spent (sum)."""
    torch.manual_seed(0)
    overrides = {"primitive_reward": primitive_reward, "affordance_penalty": 0.0, "offline_logs": "none", "reward_scale": 1.0}
    ctx = _toy_ctx(tmp_path, online_steps=37, horizon=60, overrides=overrides, wrap=_OnePerStep)
    run = MapleRun(ctx)
    run.train(None)
    online = pd.read_csv(ctx.folder.csv("train")).query("phase == 'online'")
    primitives, steps = int(online["primitives"].sum()), int(online["primitive_steps"].sum())
    assert steps == 37 and primitives < steps
    total = float(run.replay.reward[: run.replay.size].sum())
    assert run.replay.size == primitives
    assert total == pytest.approx(primitives if primitive_reward == "last" else steps)
    assert np.all(run.replay.discount[: run.replay.size] == np.float32(0.99))  # gamma per primitive, whatever its length
    ctx.close()


def test_smdp_rewards_discount_within_a_primitive_and_its_next_state_by_its_length(tmp_path):
    """primitive_reward: smdp, 1 paid per low-level step: a primitive of n steps stores
    1 + g + ... + g^(n-1) and the discount g^n, so the lengths add up to the env steps spent."""
    torch.manual_seed(0)
    gamma = 0.9
    overrides = {"primitive_reward": "smdp", "affordance_penalty": 0.0, "offline_logs": "none", "reward_scale": 1.0, "gamma": gamma}
    ctx = _toy_ctx(tmp_path, online_steps=37, horizon=60, overrides=overrides, wrap=_OnePerStep)
    run = MapleRun(ctx)
    run.train(None)
    n = run.replay.size
    lengths = np.rint(np.log(run.replay.discount[:n].astype(np.float64)) / math.log(gamma))
    assert lengths.min() >= 1 and lengths.sum() == 37 and lengths.max() > 1  # a primitive longer than one step
    np.testing.assert_allclose(run.replay.reward[:n], (1.0 - gamma**lengths) / (1.0 - gamma), rtol=1e-5)
    ctx.close()


def test_the_critic_target_discounts_each_transition_by_its_own_discount():
    torch.manual_seed(0)
    agent = HybridSAC(3, np.array([[1.0], [0.0]], np.float32), {"hidden": [8], "learning_rate": 1e-3, "gamma": 0.9, "tau": 0.01, "init_alpha": 0.5, "task_entropy_scale": 0.5})
    obs, k, x = torch.randn(4, 3), torch.tensor([0, 1, 0, 1]), torch.zeros(4, 1)
    reward, alive = torch.arange(4.0), torch.zeros(4)
    alphas = (torch.tensor(0.5), torch.tensor(0.5))
    torch.manual_seed(1)
    v_gamma = (agent.td_target(Batch(obs, k, x, reward, obs, alive), *alphas) - reward) / 0.9  # None: gamma for every transition
    torch.manual_seed(1)
    own = agent.td_target(Batch(obs, k, x, reward, obs, alive, torch.tensor([0.0, 0.5, 0.9, 1.0])), *alphas)
    torch.testing.assert_close(own, reward + torch.tensor([0.0, 0.5, 0.9, 1.0]) * v_gamma)


def _bandit_batch(n: int, k_choice: torch.Tensor, x: torch.Tensor) -> Batch:
    """A one-step problem: primitive 0 pays 1 - 4 (x - 0.5)^2 (best at x = 0.5), primitive 1 pays 0."""
    obs = torch.zeros(n, 3)
    reward = torch.where(k_choice == 0, 1.0 - 4.0 * (x[:, 0] - 0.5) ** 2, torch.zeros(n))
    return Batch(obs, k_choice, x, reward, obs, torch.ones(n))


def test_hybrid_sac_learns_a_toy_discrete_continuous_problem():
    torch.manual_seed(0)
    masks = np.array([[1.0], [0.0]], np.float32)  # primitive 0 reads one parameter, primitive 1 none
    cfg = {"hidden": [32, 32], "learning_rate": 3e-3, "gamma": 0.99, "tau": 0.05, "init_alpha": 0.1, "task_entropy_scale": 0.5}
    agent = HybridSAC(3, masks, cfg)
    for _ in range(600):
        k = torch.randint(0, 2, (128,))
        x = (torch.rand(128, 1) * 2 - 1) * (k == 0).float()[:, None]
        losses = agent.update(_bandit_batch(128, k, x))
    probs, log_pk, x, _ = agent.actor.sample(torch.zeros(1, 3))
    k, params = agent.actor.act(torch.zeros(3), deterministic=True)
    assert k == 0 and params[0] == pytest.approx(0.5, abs=0.1)
    assert float(probs[0, 0].detach()) > 0.6
    # the discrete temperature drives the choice's entropy towards 0.5 log 2, not to 0
    assert losses["task_entropy"] > 0.05
    assert math.isfinite(losses["critic_loss"]) and math.isfinite(losses["actor_loss"])
    # primitive 1's unread parameter is masked out of the sample
    assert float(x[0, 1, 0]) == 0.0


def test_the_actor_loss_is_the_exact_expectation_over_primitives():
    torch.manual_seed(0)
    masks = np.array([[1.0, 1.0], [1.0, 0.0], [0.0, 0.0]], np.float32)
    cfg = {"hidden": [16], "learning_rate": 1e-3, "gamma": 0.9, "tau": 0.01, "init_alpha": 0.5, "task_entropy_scale": 0.5}
    agent = HybridSAC(4, masks, cfg)
    obs = torch.randn(8, 4)
    torch.manual_seed(1)
    probs, log_pk, x, log_px = agent.actor.sample(obs)
    q = agent.critic.every_primitive(obs, x)
    by_hand = sum(probs[:, k] * (0.5 * log_pk[:, k] + 0.5 * log_px[:, k] - q[:, k]) for k in range(3)).mean()
    torch.manual_seed(1)
    probs2, log_pk2, x2, log_px2 = agent.actor.sample(obs)
    vectorised = (probs2 * (0.5 * log_pk2 + 0.5 * log_px2 - agent.critic.every_primitive(obs, x2))).sum(-1).mean()
    assert float(by_hand) == pytest.approx(float(vectorised), rel=1e-5)
    assert torch.all(log_px[:, 2] == 0) and torch.all(x[:, 1, 1] == 0)  # no parameters: no density


def test_every_robosuite_task_offers_a_primitive_view_with_keypoints_in_its_workspace():
    for name in ROBOSUITE:
        task = get_task(name)
        env = task.make_env(10)
        env.reset(seed=0)
        view = task.primitive_view(env)
        obs, _ = env.reset(seed=3)
        assert np.allclose(obs[view.eef_pos], env.unwrapped.raw_obs["robot0_eef_pos"])
        keypoints = view.keypoints()
        assert {"grasp", "reach", "push"} <= set(keypoints), name
        for point in np.concatenate(list(keypoints.values())):
            assert np.all(point >= view.workspace_low - 0.03) and np.all(point <= view.workspace_high + 0.03), (name, point)
        env.close()


def test_maple_on_a_task_without_a_primitive_view_is_refused_in_preflight(tmp_path, monkeypatch, capsys):
    import sys

    from harness.cli import main

    argv = ["harness", "run", "--method", "maple", "--task", "toy_reach", "--budget", "smoke", "--results", str(tmp_path / "r"), "--data-dir", str(tmp_path / "d")]
    monkeypatch.setattr(sys, "argv", argv)
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "primitive_view" in err[0] and "lift" in err[0]
    assert not (tmp_path / "r").exists()


def test_primitive_names_are_mapples_library():
    assert PRIMITIVES == ("atomic", "reach", "grasp", "push", "release")


def test_a_record_of_method_maple_fills_the_report_maple_row_with_the_step_note(tmp_path):
    from harness.report.build import ReportOptions, build_report
    from tests.test_report_helpers import write_run
    from tests.test_report_tables import _md_rows

    finals = {"block_stack": 0.4, "nut_assembly": 0.1, "door_open": 0.6, "pick_place": 0.2}
    for task, final in finals.items():
        write_run(tmp_path / "results", "maple", task, 0, (0.0, final / 2, final))
    report = build_report(ReportOptions(results=tmp_path / "results", out=tmp_path / "out", reps=20))
    row = _md_rows(report, "table1_robosuite")["MAPLE"]
    assert {column: cell.split()[0] for column, cell in row.items()} == {"BlockStack": "40.0", "NutAsm": "10.0", "DoorOpen": "60.0", "PickPlace": "20.0"}
    assert "MAPLE: env steps are low-level simulator steps" in report.files["tables/table1_robosuite.md"].decode()


def test_harness_run_maple_on_lift_smoke_end_to_end_with_the_primitive_histograms(tmp_path, monkeypatch):
    import sys

    from harness.cli import main

    results = tmp_path / "results"
    argv = ["harness", "run", "--method", "maple", "--task", "lift", "--budget", "smoke", "--results", str(results), "--data-dir", str(tmp_path / "data")]
    monkeypatch.setattr(sys, "argv", argv)
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    main()
    folder = results / "smoke" / "lift" / "maple" / "default" / "seed0"
    assert list(pd.read_csv(folder / "eval.csv")["env_steps"]) == [0, 40, 80]
    selection = pd.read_csv(folder / "selection.csv")
    assert list(selection["env_steps"]) == [0, 40, 80]
    for prefix in ("eval", "train"):
        columns = [f"{prefix}_{name}" for name in PRIMITIVES]
        sums = selection[columns].sum(axis=1)
        assert np.allclose(sums[selection["phase"] == "online"], 1.0, atol=1e-3), prefix
    train = pd.read_csv(folder / "train.csv").query("phase == 'online'")
    assert int(train["primitive_steps"].sum()) == 80
    from harness.report.build import ReportOptions, build_report

    report = build_report(ReportOptions(results=results, out=tmp_path / "report", reps=20))
    usage = report.files["tables/choice_usage_maple.md"].decode()
    assert "| Task @ env steps | " + " | ".join(PRIMITIVES) + " |" in usage and "lift @ 80 (n=1)" in usage


@pytest.mark.parametrize(("key", "valid"), [("primitive_reward", "last, sum, smdp"), ("offline_logs", "atomic, none")])
def test_an_unknown_choice_in_maples_config_is_one_line_naming_the_valid_ones(key, valid):
    from harness.errors import UserError
    from harness.method_config import resolve_config
    from methods.maple.method_maple import check_maple_config

    config = resolve_config("maple", "lift", "smoke", {})
    check_maple_config(config)
    with pytest.raises(UserError, match=f"unknown {key} 'bogus' \\(valid: {valid}\\)"):
        check_maple_config(config | {key: "bogus"})
