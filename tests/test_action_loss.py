"""The DT's action losses (methods/dt/action_loss.py) and the held-out pre-success probe."""

import numpy as np
import pandas as pd
import pytest
import torch

from harness.dataset import OfflineDataset, Trajectory
from harness.errors import UserError
from harness.method_config import resolve_config
from harness.protocol.spec import RunSpec
from harness.runner import run_one
from methods.dt.action_loss import ACTION_LOSSES, log_std_range, per_dim_nll, step_loss
from methods.dt.heldout_probe import PreSuccessProbe, heldout_indices
from methods.dt.learner import DTLearner, shape_from_config
from methods.dt.replay import ReplayBuffer
from methods.dt.training import check_learner_config
from methods.obs_normalizer import ObsNormalizer


@pytest.fixture(autouse=True)
def _one_torch_thread(monkeypatch):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


def _tensors(seed=0):
    g = torch.Generator().manual_seed(seed)
    a = torch.rand(3, 4, 2, generator=g) * 2 - 1
    mu = (torch.rand(3, 4, 2, generator=g) * 2 - 1).requires_grad_(True)
    log_std = (torch.rand(3, 4, 2, generator=g) - 1.5).requires_grad_(True)
    return a, mu, log_std


def test_the_losses_have_their_defining_gradients():
    a, mu, log_std = _tensors()
    sigma2 = (2 * log_std).exp().detach()
    # NLL: dℓ/dμ = (μ - a)/σ²
    step_loss("nll_learned_sigma", a, mu, log_std).sum().backward()
    torch.testing.assert_close(mu.grad, (mu - a).detach() / sigma2)
    # β-NLL with β = 1: the mean gets the MSE gradient (μ - a); β = 0 is the NLL
    mu.grad = None
    step_loss("beta_nll", a, mu, log_std, beta_nll_exponent=1.0).sum().backward()
    torch.testing.assert_close(mu.grad, (mu - a).detach())
    torch.testing.assert_close(step_loss("beta_nll", a, mu, log_std, beta_nll_exponent=0.0), step_loss("nll_learned_sigma", a, mu, log_std))
    # MSE: dℓ/dμ = 2(μ - a), and σ still gets the NLL's gradient (of the detached mean)
    mu.grad, log_std.grad = None, None
    step_loss("mse", a, mu, log_std).sum().backward()
    torch.testing.assert_close(mu.grad, 2 * (mu - a).detach())
    expected = torch.autograd.grad(per_dim_nll(a, mu.detach(), log_std).sum(), log_std)[0]
    torch.testing.assert_close(log_std.grad, expected)
    with pytest.raises(ValueError, match="valid: nll_learned_sigma"):
        step_loss("huber", a, mu, log_std)


def test_fixed_sigma_pins_the_log_std_range():
    cfg = {"action_loss": "nll_fixed_sigma", "fixed_log_std": -1.0, "log_std_min": -5.0, "log_std_max": 0.0}
    assert log_std_range(cfg) == (-1.0, -1.0)
    assert log_std_range(cfg | {"action_loss": "mse"}) == (-5.0, 0.0)


def test_equal_log_std_bounds_fix_sigma_and_pass_the_config_check():
    cfg = resolve_config("dt", "toy_reach", "smoke", (("action_loss", "nll_learned_sigma"), ("log_std_max", -1.0), ("log_std_min", -1.0)))
    check_learner_config(cfg)  # the pilot fixed σ this way: still accepted
    assert log_std_range(cfg) == (-1.0, -1.0)


@pytest.mark.parametrize("loss", ACTION_LOSSES)
def test_each_action_loss_trains_dt_on_the_toy_task(tmp_path, loss):
    outcome = run_one(RunSpec("dt", "toy_reach", 0, "smoke", overrides=(("action_loss", loss),)), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)
    assert outcome.state == "done"
    train = pd.read_csv(outcome.folder / "train.csv")
    offline = train[train["phase"] == "offline"]
    assert len(offline) == 2 and np.isfinite(train[["loss", "nll", "action_mse"]].to_numpy()).all()


@pytest.mark.parametrize("loss", ACTION_LOSSES)
def test_each_action_loss_fits_the_actions_of_a_batch(loss):
    torch.manual_seed(0)
    cfg = resolve_config("dt", "toy_reach", "smoke", (("action_loss", loss),))
    learner = DTLearner(shape_from_config(cfg, 3, 2, 40), cfg, ObsNormalizer(np.zeros(3, np.float32), np.ones(3, np.float32)), "cpu")
    buffer = ReplayBuffer(4, 5)
    for quality in ("expert", "noisy"):
        buffer.add(_episode(quality, 8, T=16))
    windows = buffer.windows(np.arange(buffer.n_windows))
    everywhere = windows.mask.copy()
    before = learner.action_squared_error(windows, everywhere)
    for _ in range(150):
        learner.update(learner.inputs(windows), np.ones(len(windows)))
    assert learner.action_squared_error(windows, everywhere) < 0.5 * before


def test_an_unknown_action_loss_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="action_loss='huber' is invalid"):
        run_one(RunSpec("dt", "toy_reach", 0, "smoke", overrides=(("action_loss", "huber"),)), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)


def _episode(quality, first_success, T=12):
    successes = np.zeros(T, bool)
    if first_success is not None:
        successes[first_success:] = True
    rng = np.random.default_rng(T + (first_success or 0))
    return Trajectory(rng.normal(size=(T, 3)).astype(np.float32), rng.uniform(-1, 1, (T, 2)).astype(np.float32), successes.astype(np.float32), np.zeros(T, np.int64), successes, quality=quality)


def test_the_probe_withholds_successful_expert_episodes_and_scores_only_pre_success_steps():
    dataset = OfflineDataset([_episode("expert", 7), _episode("noisy", 5), _episode("random", None), _episode("expert", 9), _episode("noisy", 0)], obs_dim=3, act_dim=2)
    assert heldout_indices(dataset, 2) == [0, 3]  # expert episodes first, the last ones in order
    assert heldout_indices(dataset, 1) == [3]
    # episode 4 succeeds at step 0 (no pre-success steps): 3 candidates, and one stays to train on
    assert heldout_indices(dataset, 3) == [] and heldout_indices(dataset, 0) == []
    probe = PreSuccessProbe(dataset, [0, 3], H=5)
    # windows of 5 steps from 0 over the steps before the first success (7 and 9): 2 + 2 windows
    assert probe.windows is not None and len(probe.windows) == 4
    assert probe.step_mask.sum() == 7 + 9
    assert PreSuccessProbe(dataset, [], H=5).windows is None
