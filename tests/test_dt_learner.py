"""The DT learner: forward shapes, causal masking, the Gaussian NLL, hindsight RTG,
window sampling and the weighted update."""

import math

import numpy as np
import pytest
import torch

from harness.dataset import Trajectory
from methods.dt.learner import DTLearner
from methods.dt.model import DecisionTransformer, DTShape, gaussian_entropy, gaussian_log_prob
from methods.dt.policy import DTPolicy, target_return
from methods.dt.replay import ReplayBuffer, hindsight_rtg
from methods.obs_normalizer import ObsNormalizer

OBS, ACT, H = 4, 2, 5


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tiny models: one thread is faster than two on a shared 2-core machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


CFG = {
    "rtg_scale": 10.0, "grad_clip": 5.0, "embed_batch_size": 16, "lr": 1e-3, "weight_decay": 0.0,
    "warmup_steps": 1, "init_temperature": 0.1, "temperature_lr": 1e-4, "target_entropy_per_dim": -1.0,
    "action_loss": "nll_learned_sigma", "beta_nll_exponent": 0.5,
}  # fmt: skip


def _shape(**kw):
    return DTShape(obs_dim=OBS, act_dim=ACT, context=H, max_timestep=50, embed_dim=16, n_layers=2, n_heads=2, dropout=0.1, **kw)


def _inputs(b=3, L=H, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (torch.randn(b, L, 1, generator=g), torch.randn(b, L, OBS, generator=g), torch.rand(b, L, ACT, generator=g) * 2 - 1, torch.arange(L).repeat(b, 1))


def _traj(T, seed=0, reward=None):
    rng = np.random.default_rng(seed)
    rewards = rng.normal(size=T).astype(np.float32) if reward is None else np.full(T, reward, np.float32)
    return Trajectory(rng.normal(size=(T, OBS)).astype(np.float32), np.tanh(rng.normal(size=(T, ACT))).astype(np.float32), rewards, rng.integers(0, 3, T), np.zeros(T, bool))


def test_forward_shapes_and_log_std_range():
    torch.manual_seed(0)
    net = DecisionTransformer(_shape()).eval()
    with torch.no_grad():
        out = net(*_inputs(b=3))
    assert out.hidden.shape == (3, H, 16) and out.mu.shape == (3, H, ACT) and out.log_std.shape == (3, H, ACT)
    assert float(out.log_std.min()) >= -5.0 and float(out.log_std.max()) <= 2.0
    short = net(*(t[:, :2] for t in _inputs(b=3)))
    assert short.mu.shape == (3, 2, ACT)
    with pytest.raises(ValueError, match="longer than the context"):
        net(*_inputs(b=1, L=H + 1))


def test_causal_masking_future_tokens_do_not_change_earlier_predictions():
    torch.manual_seed(0)
    net = DecisionTransformer(_shape()).eval()
    rtg, states, actions, steps = _inputs(b=2)
    base = net(rtg, states, actions, steps)
    t = 2
    rtg2, states2, actions2 = rtg.clone(), states.clone(), actions.clone()
    rtg2[:, t + 1 :] += 5.0
    states2[:, t + 1 :] += 5.0
    actions2[:, t:] = -actions2[:, t:]  # a_t itself comes after s_t: it must not leak into the prediction of a_t
    changed = net(rtg2, states2, actions2, steps)
    torch.testing.assert_close(changed.mu[:, : t + 1], base.mu[:, : t + 1])
    torch.testing.assert_close(changed.log_std[:, : t + 1], base.log_std[:, : t + 1])
    assert not torch.allclose(changed.mu[:, t + 1 :], base.mu[:, t + 1 :])
    states3 = states.clone()
    states3[:, t] += 1.0  # the current state does change the current prediction
    assert not torch.allclose(net(rtg, states3, actions, steps).mu[:, t], base.mu[:, t])


def test_gaussian_nll_and_entropy_of_a_known_gaussian():
    mu = torch.tensor([[0.3, -0.2], [0.0, 0.9]])
    log_std = torch.tensor([[math.log(0.5), math.log(1.5)], [math.log(0.1), math.log(0.2)]])
    a = torch.tensor([[0.5, -0.9], [1.0, -1.0]])
    normal = torch.distributions.Normal(mu, log_std.exp())
    torch.testing.assert_close(gaussian_log_prob(a, mu, log_std), normal.log_prob(a).sum(-1))
    torch.testing.assert_close(gaussian_entropy(log_std), normal.entropy().sum(-1))
    # by hand: a standard normal at its mean has log density -½ log 2π per dim
    assert float(gaussian_log_prob(torch.zeros(1, 3), torch.zeros(1, 3), torch.zeros(1, 3))) == pytest.approx(-1.5 * math.log(2 * math.pi))


def test_nll_fits_saturated_actions_with_a_small_sigma():
    """Scripted experts often output exactly ±1: the NLL must pull μ there, not inflate σ."""
    learner = _learner()
    buffer = ReplayBuffer(10, H)
    traj = _traj(12, 0)
    traj.actions[:] = np.where(traj.observations[:, :ACT] > 0, 1.0, -1.0)  # a deterministic, saturated expert
    buffer.add(traj)
    windows = buffer.windows(np.arange(12))
    x = learner.inputs(windows)
    for _ in range(150):
        learner.update(x, np.ones(12))
    learner.model.eval()
    with torch.no_grad():
        out = learner.model(x.rtg, x.states, x.actions, x.timesteps)
    m = torch.as_tensor(windows.mask)
    err = (out.mu.clamp(-1, 1) - x.actions).abs()[m].mean()
    assert float(err) < 0.3 and float(out.log_std.exp()[m].mean()) < 0.5


def test_hindsight_rtg_is_the_reverse_cumulative_sum_of_achieved_rewards():
    np.testing.assert_allclose(hindsight_rtg(np.array([1.0, 2.0, 3.0, -1.0])), [5.0, 4.0, 2.0, -1.0])
    buffer = ReplayBuffer(10, H)
    traj = _traj(7, seed=3)
    buffer.add(traj)
    w = buffer.windows(np.arange(7))
    for t in range(7):
        valid = w.mask[t]
        np.testing.assert_allclose(w.rtg[t][valid], [traj.rewards[s:].sum() for s in range(t, min(t + H, 7))], rtol=1e-5)


def test_windows_padding_ids_refs_and_fifo_eviction():
    buffer = ReplayBuffer(2, H)
    buffer.add(_traj(3, 0))
    buffer.add(_traj(8, 1))
    assert buffer.n_windows == 11 and buffer.n_trajectories == 2
    w = buffer.windows(np.array([0, 2, 3, 10]))
    assert w.mask.sum(1).tolist() == [3, 1, 5, 1]
    assert w.timesteps[2].tolist() == [0, 1, 2, 3, 4] and w.timesteps[3, 0] == 7
    assert (w.observations[0, 3:] == 0).all() and (w.stages[0, 3:] == -1).all()
    refs = buffer.refs(np.array([2, 3, 10]))
    assert refs.tolist() == [[0, 2], [1, 0], [1, 7]]
    change = buffer.add(_traj(4, 2))
    assert (change.evicted_trajectories, change.evicted_windows, change.added_windows) == (1, 3, 4)
    np.testing.assert_array_equal(buffer.ids_of(refs), [0, 7])  # the first window was evicted
    assert buffer.n_windows == 12


def test_uniform_window_sampling_covers_every_window_uniformly():
    """Chi-square goodness of fit of 40k uniform draws over the 23 windows of three trajectories."""
    from scipy import stats

    from methods.dt.sampling.sampler_api import ExperienceSampler

    buffer = ReplayBuffer(10, H)
    for T, s in ((5, 0), (11, 1), (7, 2)):
        buffer.add(_traj(T, s))
    sampler = ExperienceSampler({}, seed=0, n_stages=3)
    counts = np.zeros(buffer.n_windows)
    for _ in range(625):
        batch = sampler.sample(buffer, None, 64, 0)
        np.testing.assert_allclose(batch.weights, 1 / 64)
        np.add.at(counts, batch.ids, 1)
    assert (counts > 0).all()
    assert stats.chisquare(counts).pvalue > 1e-3
    # and a non-uniform draw would fail the same check
    skewed = counts.copy()
    skewed[0] += 400
    skewed[1:] -= 400 / (len(counts) - 1)
    assert stats.chisquare(skewed).pvalue < 1e-3


def _learner(seed=0):
    torch.manual_seed(seed)
    return DTLearner(_shape(), CFG, ObsNormalizer(np.zeros(OBS, np.float32), np.ones(OBS, np.float32)), "cpu")


def test_update_uses_the_weighted_window_nll_and_learns():
    learner = _learner()
    buffer = ReplayBuffer(10, H)
    buffer.add(_traj(12, 0))
    windows = buffer.windows(np.arange(12))
    x = learner.inputs(windows)
    before = learner.eval_window_nll(windows)
    assert before.shape == (12,)
    torch.manual_seed(1)
    stats = [learner.update(x, np.ones(12)) for _ in range(30)]
    after = learner.eval_window_nll(windows)
    assert after.mean() < before.mean()
    assert stats[0].window_nll.shape == (12,) and learner.updates == 30
    # weights are self-normalised: scaling them changes nothing
    a, b = _learner(), _learner()
    torch.manual_seed(2)
    sa = a.update(x, np.arange(1, 13, dtype=float))
    torch.manual_seed(2)
    sb = b.update(x, 10 * np.arange(1, 13, dtype=float))
    assert sa.loss == pytest.approx(sb.loss, rel=1e-6)
    # zero weight on a window: it does not contribute to the weighted NLL
    c = _learner()
    w = np.zeros(12)
    w[3] = 1.0
    torch.manual_seed(3)
    sc = c.update(x, w)
    assert sc.nll == pytest.approx(float(sc.window_nll[3]), rel=1e-5)


def test_embedding_and_mc_dropout_signals():
    learner = _learner()
    buffer = ReplayBuffer(10, H)
    buffer.add(_traj(9, 0))
    windows = buffer.windows(np.arange(9))
    z1, z2 = learner.embed(windows), learner.embed(windows)
    assert z1.shape == (9, 16)
    np.testing.assert_array_equal(z1, z2)  # eval mode: no dropout
    means = learner.mc_action_means(windows, 4)
    assert means.shape == (4, 9, H, ACT)
    assert means[:, windows.mask].std(0).max() > 0  # dropout on: the passes differ
    assert (means[:, ~windows.mask] == 0).all()


def test_policy_context_rtg_and_target_return():
    assert target_return(10.0, 1.5) == 15.0 and target_return(-10.0, 1.5) == -5.0 and target_return(-4.0, 1.0) == -4.0
    learner = _learner()
    policy = DTPolicy(learner, target=3.0, horizon=12)
    policy.reset()
    acts = []
    for t in range(12):
        acts.append(policy.act(np.full(OBS, t, np.float32)))
        policy.observe(0.5)
    assert all(a.shape == (ACT,) and np.abs(a).max() < 1 for a in acts)
    assert policy.current_rtg == pytest.approx(3.0 - 6.0)
    np.testing.assert_allclose(policy.rtg[:3], [3.0, 2.5, 2.0])
    policy.reset()
    again = policy.act(np.full(OBS, 0, np.float32))
    np.testing.assert_array_equal(again, acts[0])  # deterministic and reset
