"""The ManiSkill task suite: contract of the adapter (shapes, determinism, truncation, success and
stage labels), RGB-D observations, the one-line failures (no Vulkan device, missing assets), the
offline logs of pick_cube and smoke runs through the CLI (bc and e2dt on state, dt on rgbd).

Outside CI the module is skipped when ManiSkill is not installed or no Vulkan device is usable
(see tasks/maniskill/README.md for the one system step); in CI (CI=true) that is a failure instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
IN_CI = os.environ.get("CI") == "true"


def _require_maniskill() -> None:
    from harness.errors import UserError

    try:
        from tasks.maniskill.env import check_vulkan, import_maniskill

        import_maniskill()
        check_vulkan()
    except UserError as exc:
        if IN_CI:
            raise
        pytest.skip(f"ManiSkill tasks not usable here: {exc}", allow_module_level=True)


_require_maniskill()

from harness.errors import UserError  # noqa: E402
from harness.logs.cache import LogsSpec, load_or_make_logs  # noqa: E402
from harness.registry import get_task  # noqa: E402
from tasks.maniskill.env import missing_assets  # noqa: E402


def _cli(args: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "harness.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        cwd=ROOT,
        env=os.environ | {"HARNESS_QUIET": "1", "PYTHONPATH": str(ROOT)} | (env or {}),
    )


def _finish(proc: subprocess.Popen, timeout: float) -> subprocess.CompletedProcess:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"harness {' '.join(proc.args[3:])} did not finish within {timeout} s (waiting for input?): {err[-500:]}")
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def error_lines(proc: subprocess.CompletedProcess) -> list[str]:
    return [line for line in proc.stderr.splitlines() if line.strip()]


def _run_args(task: str, folder: Path, method: str = "bc", *extra: str) -> list[str]:
    return ["run", "--method", method, "--task", task, "--budget", "smoke", "--results", str(folder / "res"), "--data-dir", str(folder / "data"), *extra]


def _data_args(task: str, folder: Path) -> list[str]:
    return ["data", "--task", task, "--budget", "smoke", "--data-dir", str(folder / "data")]


@pytest.fixture(scope="module")
def failing_runs(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    """CLI commands that must fail at once with one line, started together (each is mostly start-up time).

    They go through `harness data`, which checks the task before anything else. (`harness run`
    now hands per-job failures to its launcher, which records them as failed jobs, exit 1.)"""
    cases = {"pick_ycb": {}, "no_vulkan": {"VK_ICD_FILENAMES": "/nonexistent.json"}}
    started = {}
    for case, env in cases.items():
        folder = tmp_path_factory.mktemp(case)
        started[case] = (_cli(_data_args("pick_cube" if case == "no_vulkan" else case, folder), env), folder)
    return {case: (_finish(proc, timeout=90), folder) for case, (proc, folder) in started.items()}


@pytest.fixture(scope="module")
def pick_env():
    env = get_task("pick_cube").make_env(40)
    yield env
    env.close()


@pytest.fixture(scope="module")
def stack_env():
    env = get_task("stack_cube").make_env(40)
    yield env
    env.close()


def _rollout(env, seed: int, steps: int) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(7)
    observations, states, infos = [obs], [env.unwrapped.get_state()], [info]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        assert isinstance(reward, float) and terminated is False
        observations.append(obs)
        states.append(env.unwrapped.get_state())
        infos.append(info)
    return np.array(observations), np.array(states), infos


@pytest.mark.parametrize("env_name", ["pick_env", "stack_env"])
def test_state_mode_contract_and_determinism(env_name, request):
    env = request.getfixturevalue(env_name)
    raw = env.unwrapped
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (sum(raw.obs_key_sizes),)
    assert env.action_space.shape == (7,) and np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert len(raw.obs_keys) == len(raw.obs_key_sizes) and raw.obs_keys[:2] == ("agent_qpos", "agent_qvel")
    obs_a, states_a, infos = _rollout(env, seed=3, steps=12)
    obs_b, states_b, _ = _rollout(env, seed=3, steps=12)
    obs_c, _, _ = _rollout(env, seed=4, steps=0)
    assert obs_a.dtype == np.float32 and obs_a.shape == (13, env.observation_space.shape[0])
    assert states_a.ndim == 2 and states_a.shape[1] > 0
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(states_a, states_b)
    assert not np.allclose(obs_a[0], obs_c[0]), "different seeds must give different initial states"
    assert all(type(i["success"]) is bool and isinstance(i["stage"], int) for i in infos)
    # a seeded reset followed by unseeded ones replays
    env.reset(seed=11)
    first, _ = env.reset()
    env.reset(seed=11)
    again, _ = env.reset()
    np.testing.assert_array_equal(first, again)


def test_truncation_at_horizon_and_no_termination_on_success():
    task = get_task("pick_cube")
    env = task.make_env(35)
    expert = task.make_expert()
    obs, info = env.reset(seed=5)
    expert.reset(env, np.random.default_rng(0))
    stages, successes, truncations = [info["stage"]], [], []
    for _ in range(35):
        obs, _, terminated, truncated, info = env.step(expert.act(obs, env))
        assert terminated is False
        stages.append(info["stage"])
        successes.append(info["success"])
        truncations.append(truncated)
    env.close()
    assert truncations == [False] * 34 + [True]
    assert any(successes), "the scripted expert solves PickCube within 35 steps"
    assert set(stages) <= set(range(len(task.stage_names))) and max(stages) == len(task.stage_names) - 1
    assert stages[0] == 0 and 1 in stages  # reach, then grasp on the way to the goal


def test_rotate_valve_expert_turns_the_valve():
    """The D'Claw finger-gait expert reaches ManiSkill's success (valve turned by pi/2) on at least
    2 of 3 seeded episodes; seeds 0-2 need one push stroke (seed 0) and two (seeds 1, 2)."""
    task = get_task("rotate_valve")
    assert task.env_id == "RotateValveLevel0-v1"
    env = task.make_env(task.default_horizon)
    expert = task.make_expert()
    turned = []
    for seed in (0, 1, 2):
        obs, info = env.reset(seed=seed)
        expert.reset(env, np.random.default_rng(seed))
        stages = [info["stage"]]
        for _ in range(task.default_horizon):
            action = expert.act(obs, env)
            assert action.shape == (9,) and action.dtype == np.float32 and np.all(np.abs(action) <= 1)
            obs, _, _, _, info = env.step(action)
            stages.append(info["stage"])
            if info["success"]:
                break
        turned.append(info["success"])
        if info["success"]:
            assert stages[-1] == len(task.stage_names) - 1 and 2 in stages  # "rotating" on the way to "turned"
    env.close()
    assert sum(turned) >= 2, turned


def test_rgbd_step_shapes_and_dtypes():
    env = get_task("pick_cube_rgbd").make_env(5)
    raw = env.unwrapped
    obs, _ = env.reset(seed=0)
    obs, _, _, _, info = env.step(np.zeros(7, dtype=np.float32))
    env.close()
    assert raw.image_shape == (4, 128, 128) and raw.obs_keys[-1] == "image"
    assert raw.image_offset == sum(raw.obs_key_sizes[:-1]) and obs.shape == (raw.image_offset + 4 * 128 * 128,)
    assert obs.dtype == np.float32 and env.observation_space.shape == obs.shape
    image = obs[raw.image_offset :].reshape(raw.image_shape)
    assert image.min() >= 0.0 and image.max() <= 1.0 and image[:3].std() > 0.01 and image[3].std() > 0.01
    assert "extra_obj_pose" not in raw.obs_keys  # no privileged object state in image observations
    assert type(info["success"]) is bool


def test_missing_assets_fail_fast_with_the_download_command(failing_runs):
    task = get_task("pick_ycb")
    if not missing_assets(task.env_id):
        pytest.skip(f"{task.env_id} assets are installed here")
    proc, folder = failing_runs["pick_ycb"]
    assert proc.returncode == 2, proc.stderr
    lines = error_lines(proc)
    assert len(lines) == 1 and f"python -m mani_skill.utils.download_asset {task.env_id} -y" in lines[0], proc.stderr
    assert "(y|n)" not in proc.stdout + proc.stderr
    assert not (folder / "data").exists()


@pytest.mark.parametrize("task_name", ["turn_faucet", "turn_faucet_rgbd", "pick_ycb_rgbd"])
def test_missing_assets_are_checked_before_maniskill_is_asked(task_name):
    task = get_task(task_name)
    if not missing_assets(task.env_id):
        pytest.skip(f"{task.env_id} assets are installed here")
    for attempt in (task.check_available, lambda: task.make_env(10)):
        with pytest.raises(UserError, match=f"python -m mani_skill.utils.download_asset {task.env_id} -y"):
            attempt()


def test_missing_vulkan_device_is_one_line_with_the_fix(failing_runs):
    proc, folder = failing_runs["no_vulkan"]
    assert proc.returncode == 2, proc.stderr
    lines = error_lines(proc)
    assert len(lines) == 1 and "Vulkan" in lines[0] and "mesa_system_deps.sh" in lines[0] and "mesa-vulkan-drivers" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (folder / "data").exists()


def test_offline_logs_for_pick_cube(tmp_path):
    task = get_task("pick_cube")
    spec = LogsSpec(task="pick_cube", episodes=3, mix=(("expert", 2 / 3), ("random", 1 / 3)), seed=0, horizon=30)
    dataset = load_or_make_logs(task, spec, tmp_path)
    env = task.make_env(30)
    keys, sizes = env.unwrapped.obs_keys, env.unwrapped.obs_key_sizes
    obs_dim = env.observation_space.shape[0]
    env.close()
    assert len(dataset.trajectories) == 3 and dataset.obs_dim == obs_dim and dataset.act_dim == 7
    by_level = {t.quality: t for t in dataset.trajectories}
    assert set(by_level) == {"expert", "random"}
    assert all(t.success_once for t in dataset.trajectories if t.quality == "expert")
    assert all(len(t.actions) == 30 and t.stages.max() <= 3 for t in dataset.trajectories)
    with h5py.File(spec.path(tmp_path), "r") as f:
        demo = f["data/demo_0"]
        assert [demo["obs"][k].shape[1] for k in keys] == list(sizes)
        assert demo["states"].shape[0] == 30
    again = load_or_make_logs(task, spec, tmp_path)  # cached, same file
    assert again.sha256 == dataset.sha256


def _finished_eval_csv(results: Path, task: str, method: str) -> list[str]:
    evals = list((results / "smoke" / task / method).glob("*/seed0/eval.csv"))
    assert len(evals) == 1 and (evals[0].parent / "summary.json").exists(), (task, method)
    lines = evals[0].read_text().splitlines()
    assert lines[0].startswith("env_steps,") and len(lines) == 4  # evaluations at 0, 40, 80 env steps
    return lines


# A hang guard, not a speed target: alone these runs take about 2 min; on a machine shared with
# benchmark runs and the other xdist worker one took over 400 s (session 14's fresh-clone check).
CLI_RUN_TIMEOUT_S = 900


def test_bc_and_e2dt_smoke_runs_through_the_cli(tmp_path):
    proc = _finish(_cli(_run_args("pick_cube", tmp_path, "bc,e2dt")), timeout=CLI_RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for method in ("bc", "e2dt"):
        _finished_eval_csv(tmp_path / "res", "pick_cube", method)
    selection = (tmp_path / "res" / "smoke" / "pick_cube" / "e2dt" / "default" / "seed0" / "selection.csv").read_text().splitlines()
    assert len(selection) == 1 + 4  # a k-DPP refresh every K = 20 of the 80 online updates
    assert list((tmp_path / "data" / "pick_cube").glob("*.hdf5"))


def test_rgbd_dt_smoke_run_through_the_cli(tmp_path):
    """`--obs-mode rgbd`: the run's task is pick_cube_rgbd, its logs hold the image, the DT has its CNN."""
    proc = _finish(_cli(_run_args("pick_cube", tmp_path, "dt", "--obs-mode", "rgbd")), timeout=CLI_RUN_TIMEOUT_S)
    assert proc.returncode == 0, proc.stderr[-2000:]
    _finished_eval_csv(tmp_path / "res", "pick_cube_rgbd", "dt")
    (logs,) = (tmp_path / "data" / "pick_cube_rgbd").glob("*.hdf5")
    with h5py.File(logs, "r") as f:
        image = f["data/demo_0/obs/image"]
        assert image.shape[1] == 4 * 128 * 128 and image.compression == "lzf"


def test_sim_backend_cpu_is_todays_environment(pick_env):
    """--sim-backend cpu (the default, and what auto gives without CUDA) resolves to exactly the
    options make_env used before the option existed: the same rollouts as the default env."""
    import torch

    task = get_task("pick_cube")
    assert task.sim_options("cpu", "auto") == {"sim_backend": "cpu", "render_backend": "none"}
    assert get_task("pick_cube_rgbd").sim_options("cpu", "auto") == {"sim_backend": "cpu", "render_backend": "cpu"}
    if not torch.cuda.is_available():
        assert task.sim_options("auto", "auto") == task.sim_options("cpu", "auto")
    env = task.make_env(40, **task.sim_options("cpu", "auto"))
    try:
        for got, expected in zip(_rollout(env, seed=3, steps=8), _rollout(pick_env, seed=3, steps=8), strict=True):
            assert got == expected if isinstance(got, list) else np.array_equal(got, expected)
    finally:
        env.close()
    assert task.make_vector_env(40, 4, **task.sim_options("cpu", "auto")) is None  # the CPU backend: the harness vectorises make_env


def test_sim_backend_gpu_without_a_gpu_is_one_line(tmp_path, capsys):
    import torch

    from harness.cli import main

    if torch.cuda.is_available():
        assert get_task("pick_cube").sim_options("gpu", "auto") == {"sim_backend": "gpu", "render_backend": "none"}
        return
    with pytest.raises(UserError, match="no CUDA device is available here"):
        get_task("pick_cube").sim_options("gpu", "auto")
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--method", "bc", "--task", "pick_cube", "--budget", "smoke", "--sim-backend", "gpu", "--results", str(tmp_path / "res")])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert exit_info.value.code == 2 and len(lines) == 1 and "--sim-backend gpu" in lines[0] and "valid: auto, cpu" in lines[0]
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize(("task_name", "steps"), [("pick_cube", 30), ("stack_cube", 45), ("rotate_valve", 40)])
def test_batched_env_of_one_matches_the_single_env(task_name, steps):
    """ManiSkillVectorEnv (ManiSkill's batched env behind gymnasium's VectorEnv; on the GPU it
    holds many scenes) with a batch of one on the CPU backend: the same observations, rewards,
    truncation, success and batched stage labels as ManiSkillEnv along the scripted expert's
    episode; after the horizon the next step resets the batch (NEXT_STEP autoreset)."""
    from tasks.maniskill.vector_env import ManiSkillVectorEnv

    task = get_task(task_name)
    single = task.make_env(steps, **task.sim_options("cpu", "auto"))
    vec = ManiSkillVectorEnv(task.env_id, steps, 1, task.batched_stage_fn, obs_mode=task.obs_mode, camera=task.camera, control_mode=task.control_mode, sim_backend="cpu", render_backend="none", make_kwargs=task.make_kwargs)
    try:
        assert vec.single_observation_space.shape == single.observation_space.shape and vec.observation_space.shape == (1, *single.observation_space.shape)
        obs, info = single.reset(seed=5)
        vec_obs, vec_info = vec.reset(seed=5)
        assert np.array_equal(vec_obs[0], obs) and vec_info["stage"][0] == info["stage"]
        expert = task.make_expert()
        expert.reset(single, np.random.default_rng(0))
        stages = []
        for _ in range(steps):
            action = expert.act(obs, single)
            obs, reward, _, truncated, info = single.step(action)
            vec_obs, vec_reward, vec_terminated, vec_truncated, vec_info = vec.step(action[None])
            assert np.array_equal(vec_obs[0], obs) and vec_reward[0] == np.float32(reward) and not vec_terminated[0] and vec_truncated[0] == truncated
            assert (bool(vec_info["success"][0]), int(vec_info["stage"][0])) == (info["success"], info["stage"])
            stages.append(info["stage"])
        assert max(stages) >= 2, stages  # the comparison covered more than the first stage
        reset_obs, rewards, _, truncations, _ = vec.step(np.zeros((1, *single.action_space.shape), dtype=np.float32))
        assert rewards[0] == 0.0 and not truncations[0] and reset_obs.shape == vec_obs.shape
    finally:
        single.close()
        vec.close()
