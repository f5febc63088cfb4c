"""SynthER (methods/synther/): the EDM sampler recovers a known 2-D Gaussian mixture, the
transition normalisation round trip, valid synthetic transitions, 50/50 batches, the fidelity
checks on known answers, a CLI smoke run on lift, a real `kill -9` resume, and the report's
SynthER row filled by `synther` records."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

from harness.records.checkpoint_file import load_checkpoint_file
from methods.synther.diffusion import DiffusionSettings, TransitionDiffusion
from methods.synther.fidelity import fidelity, mean_wasserstein1, nearest_neighbour_dynamics_error
from methods.synther.normalizer import TransitionNormalizer, Transitions, to_valid_transitions
from tests.crash_helpers import killable_harness

MEANS = np.array([[-2.0, 0.0], [2.0, 1.0]])
COVS = np.array([[[0.30, 0.10], [0.10, 0.20]], [[0.15, -0.05], [-0.05, 0.40]]])
WEIGHTS = np.array([0.4, 0.6])


def _mixture(n: int, rng: np.random.Generator) -> np.ndarray:
    comp = rng.choice(2, size=n, p=WEIGHTS)
    return np.stack([rng.multivariate_normal(MEANS[c], COVS[c]) for c in comp]).astype(np.float32)


def test_the_edm_sampler_recovers_a_2d_gaussian_mixture():
    torch.manual_seed(0)
    data = _mixture(4000, np.random.default_rng(0))
    x = np.concatenate([data, np.zeros((len(data), 1), np.float32)], axis=1)  # dim 2: the done flag, 0
    settings = DiffusionSettings(width=64, blocks=2, train_steps=1500, batch_size=256, learning_rate=1e-3, ema_beta=0.99, ema_update_every=1, sample_steps=32, sample_batch=3000)
    model = TransitionDiffusion(3, settings)
    model.fit(x)
    samples = model.sample_flat(3000)
    assert np.abs(samples[:, 2]).max() < 0.5  # the constant done dimension stays below threshold
    points = samples[:, :2]
    nearest = np.linalg.norm(points[:, None] - MEANS[None], axis=2).argmin(axis=1)
    for c in range(2):
        mine = points[nearest == c]
        assert abs(len(mine) / len(points) - WEIGHTS[c]) < 0.06
        assert np.abs(mine.mean(axis=0) - MEANS[c]).max() < 0.15
        assert np.abs(np.cov(mine.T) - COVS[c]).max() < 0.12


def test_normalisation_round_trips_and_leaves_done_alone():
    rng = np.random.default_rng(1)
    x = rng.normal(3.0, 5.0, size=(500, 6)).astype(np.float32)
    x[:, 2] = 7.0  # a constant dimension: scale 1, no division by zero
    x[:, -1] = rng.integers(0, 2, 500)
    norm = TransitionNormalizer.fit(x)
    z = norm.normalize(x)
    np.testing.assert_allclose(norm.denormalize(z), x, rtol=1e-5, atol=1e-4)
    np.testing.assert_array_equal(z[:, -1], x[:, -1])
    np.testing.assert_allclose(z[:, :2].mean(axis=0), 0.0, atol=1e-5)
    np.testing.assert_allclose(z[:, :2].std(axis=0), 1.0, atol=1e-4)
    assert np.all(z[:, 2] == 0.0)


def test_synthetic_transitions_have_the_right_shapes_and_ranges():
    obs_dim, act_dim = 5, 3
    real = Transitions(*(np.random.default_rng(2).normal(size=s).astype(np.float32) for s in ((300, obs_dim), (300, act_dim), (300,), (300, obs_dim))), dones=np.zeros(300, np.float32))
    real.actions[:] = np.clip(real.actions, -1, 1)
    real.dones[::7] = 1.0
    torch.manual_seed(0)
    model = TransitionDiffusion(2 * obs_dim + act_dim + 2, DiffusionSettings(width=32, blocks=1, train_steps=50, sample_steps=8, sample_batch=64))
    model.fit(real.flat())
    synthetic = model.sample(200, obs_dim, act_dim)
    assert synthetic.obs.shape == synthetic.next_obs.shape == (200, obs_dim)
    assert synthetic.actions.shape == (200, act_dim) and synthetic.rewards.shape == synthetic.dones.shape == (200,)
    assert np.all(np.abs(synthetic.actions) <= 1.0) and set(np.unique(synthetic.dones)) <= {0.0, 1.0}
    wild = to_valid_transitions(np.full((4, 2 * obs_dim + act_dim + 2), 9.0, np.float32), obs_dim, act_dim)
    assert np.all(wild.actions == 1.0) and np.all(wild.dones == 1.0) and np.all(wild.obs == 9.0)


def test_batches_are_half_real_half_synthetic():
    from methods.synther.mixed_buffer import MixedReplayBuffer

    space = gym.spaces.Box(-10, 10, (4,), np.float32)
    buffer = MixedReplayBuffer(100, space, gym.spaces.Box(-1, 1, (2,), np.float32), device="cpu", real_ratio=0.5)
    for _ in range(50):
        buffer.add(np.ones((1, 4)), np.ones((1, 4)), np.zeros((1, 2)), np.array([1.0]), np.array([False]), [{}])
    assert (buffer.sample(64).observations == 1).all()  # no synthetic store yet: all real
    n = 1000
    buffer.set_synthetic(Transitions(-np.ones((n, 4), np.float32), np.zeros((n, 2), np.float32), -np.ones(n, np.float32), -np.ones((n, 4), np.float32), np.zeros(n, np.float32)))
    batch = buffer.sample(256)
    assert batch.observations.shape == (256, 4) and batch.rewards.shape == batch.dones.shape == (256, 1)
    real = batch.observations[:, 0] == 1
    assert int(real.sum()) == 128 and bool((batch.rewards[real] == 1).all()) and bool((batch.rewards[~real] == -1).all())
    assert buffer.real_transitions().obs.shape == (50, 4)  # the diffusion model's data: real only


def test_fidelity_checks_give_known_answers():
    rng = np.random.default_rng(3)
    real = rng.normal(size=(2000, 3))
    assert mean_wasserstein1(real, real, np.random.default_rng(0), n=2000) == pytest.approx(0.0, abs=1e-12)
    assert mean_wasserstein1(real + real.std(axis=0), real, np.random.default_rng(0), n=2000) == pytest.approx(1.0, abs=1e-9)  # a shift of one std
    sa, nxt = rng.normal(size=(100, 4)), rng.normal(size=(100, 2))
    assert nearest_neighbour_dynamics_error(sa, nxt, sa, nxt) == 0.0
    assert nearest_neighbour_dynamics_error(sa, nxt + 2.0, sa, nxt) == pytest.approx(4.0)
    flat = rng.normal(size=(3000, 2 + 1 + 1 + 2 + 1))  # obs 2, act 1
    flat[:, 4:6] = flat[:, :2] + flat[:, 2:3]  # s' = s + a: a deterministic transition model
    checks = fidelity(flat, flat, 2, 1, np.random.default_rng(0))
    assert checks["w1"] < 0.05 and checks["dyn_err"] < 0.05 and checks["dyn_err_real"] < 0.05
    broken = flat.copy()
    broken[:, 4:6] = np.random.default_rng(1).permutation(flat[:, 4:6])  # right marginals, wrong dynamics
    wrong = fidelity(broken, flat, 2, 1, np.random.default_rng(0))
    assert wrong["w1"] < 0.1 and wrong["dyn_err"] > 1.0


def _cli_args(task, results, data):
    return ("run", "--method", "synther", "--task", task, "--budget", "smoke", "--device", "cpu", "--workers", "1", "--results", str(results), "--data-dir", str(data))


ONE_THREAD = {"HARNESS_TORCH_THREADS": "1", "HARNESS_CHECKPOINT_EVERY_S": "0"}
TIMINGS = ("wall_s", "eval_wall_s", "diffusion_s", "sample_s")


def test_cli_smoke_run_on_lift_logs_retrains_with_their_fidelity(tmp_path):
    proc = killable_harness(*_cli_args("lift", tmp_path / "results", tmp_path / "data"), env={"HARNESS_TORCH_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr + proc.stdout
    folder = tmp_path / "results" / "smoke" / "lift" / "synther" / "default" / "seed0"
    summary = json.loads((folder / "summary.json").read_text())
    evals = pd.read_csv(folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80] and summary["final_success_once"] == evals["success_once"].iloc[-1]
    train = pd.read_csv(folder / "train.csv")
    retrains = train[train["phase"] == "retrain"]
    assert list(retrains["env_steps"]) == [0, 40]  # on the logs, then every retrain_every = 40 env steps
    # the retrain at env step 40 runs in step 40's callback, before SB3 stores that step: 39 new
    assert (retrains["synthetic"] == 256).all() and list(retrains["real_transitions"].diff().dropna()) == [39]
    for column in ("w1", "dyn_err", "dyn_err_real", "diffusion_s", "sample_s"):
        assert np.isfinite(retrains[column]).all() and (retrains[column] >= 0).all(), column
    online = train[train["phase"] == "online"]
    # 20 offline + UTD 2 per env step after learning_starts 10; the budget's last step ends
    # SB3's learn before its gradient phase (as for sac)
    assert online["updates"].iloc[-1] == 20 + 2 * (80 - 10 - 1)


def _records(folder):
    return {name: pd.read_csv(folder / f"{name}.csv", keep_default_na=False).drop(columns=list(TIMINGS), errors="ignore") for name in ("eval", "train")}


def _final_state(folder):
    last = load_checkpoint_file(folder / "checkpoints" / "last.pt")["method"]
    diffusion = load_checkpoint_file(folder / "checkpoints" / last["extra"][0])
    replay = load_checkpoint_file(folder / "checkpoints" / last["sb3_replay"])
    return diffusion, replay["synthetic"]


def test_kill_9_resumes_to_the_records_and_state_of_an_uninterrupted_run(tmp_path):
    data = tmp_path / "data"
    ref = killable_harness(*_cli_args("toy_reach", tmp_path / "reference", data), env=ONE_THREAD)
    assert ref.returncode == 0, ref.stderr + ref.stdout
    killed = killable_harness(*_cli_args("toy_reach", tmp_path / "results", data), kill="evaluation:2", env=ONE_THREAD)
    assert killed.returncode == -9, killed.stderr + killed.stdout
    folder = tmp_path / "results" / "smoke" / "toy_reach" / "synther" / "default" / "seed0"
    assert not (folder / "summary.json").exists()
    resumed = killable_harness(*_cli_args("toy_reach", tmp_path / "results", data), env=ONE_THREAD)
    assert resumed.returncode == 0, resumed.stderr + resumed.stdout
    assert len(json.loads((folder / "status.json").read_text())["resumed_at"]) == 1
    ref_folder = tmp_path / "reference" / "smoke" / "toy_reach" / "synther" / "default" / "seed0"
    expected, got = _records(ref_folder), _records(folder)
    for name in expected:
        pd.testing.assert_frame_equal(expected[name], got[name], obj=f"synther {name}.csv")
    (ref_diff, ref_syn), (diff, syn) = _final_state(ref_folder), _final_state(folder)
    for part in ("net", "ema"):  # the last diffusion model and its EMA
        assert ref_diff[part].keys() == diff[part].keys()
        for key in ref_diff[part]:
            assert torch.equal(ref_diff[part][key], diff[part][key]), (part, key)
    for field in ("obs", "actions", "rewards", "next_obs", "dones"):  # the synthetic store
        np.testing.assert_array_equal(getattr(ref_syn, field), getattr(syn, field))


def test_synther_records_fill_the_reports_synther_row(tmp_path):
    from harness.report.build import ReportOptions, build_report
    from tests.test_report_helpers import write_run

    results = tmp_path / "results"
    for seed, final in enumerate([0.5, 0.6, 0.7]):
        write_run(results, "synther", "pick_place", seed, (0.1, 0.3, final))
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=50, compare_paper=True, tasks=["pick_place"]))
    text = report.files["tables/table1_robosuite.md"].decode()
    row = next(line for line in text.splitlines() if line.startswith("| SynthER "))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[0] == "SynthER" and any(c.startswith("60.0 [") or c.startswith("**60.0 [") for c in cells[1:])
    assert "60.5 ± 2.0" in cells  # the paper's SynthER PickPlace value beside it
