"""The E²DT sampler and its ablations: selection rows, refresh schedule, mixed replay, and that
the ablations differ from E²DT only in the documented step."""

import numpy as np
import pytest
import torch

from harness.dataset import Trajectory
from harness.errors import UserError
from harness.method_config import parse_overrides, resolve_config
from methods.dt.learner import DTLearner, shape_from_config
from methods.dt.replay import ReplayBuffer
from methods.dt.sampling import e2dt_sampler as e2dt_module
from methods.dt.sampling.diversity_only import DiversityOnlySampler
from methods.dt.sampling.e2dt_sampler import E2DTSampler
from methods.dt.sampling.quality_only import QualityOnlySampler
from methods.dt.sampling.selection_record import SELECTION_COLUMNS
from methods.dt.sampling.uniform import UniformSampler
from methods.obs_normalizer import ObsNormalizer
from methods.selection.debiased_weights import debiased_weights
from methods.selection.kdpp_greedy import greedy_kdpp_map

OBS, ACT, N_STAGES = 4, 2, 3


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tiny models: one thread is faster than two on a shared 2-core machine."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _cfg(method="e2dt", **overrides):
    cfg = resolve_config(method, "toy_reach", "smoke", ())
    cfg.update(N=40, K=5, batch_size=10)
    cfg.update(overrides)
    return cfg


def _setup(cfg, seed=0, n_traj=6, T=15):
    rng = np.random.default_rng(seed)
    buffer = ReplayBuffer(100, cfg["H"])
    for i in range(n_traj):
        buffer.add(
            Trajectory(
                rng.normal(size=(T, OBS)).astype(np.float32),
                np.tanh(rng.normal(size=(T, ACT))).astype(np.float32),
                rng.normal(size=T).astype(np.float32),
                np.minimum(np.arange(T) // 5, 2) if i % 2 else np.zeros(T, np.int64),
                np.zeros(T, bool),
            )
        )
    torch.manual_seed(seed)
    learner = DTLearner(shape_from_config(cfg, OBS, ACT, 50), cfg, ObsNormalizer(np.zeros(OBS, np.float32), np.ones(OBS, np.float32)), "cpu")
    return buffer, learner


def _sampler(cls, cfg, rows):
    return cls(cfg, seed=3, n_stages=N_STAGES, log_selection=lambda **row: rows.append(row))


def test_refresh_writes_a_row_with_the_documented_columns_and_selects_k_windows():
    cfg = _cfg()
    buffer, learner = _setup(cfg)
    rows = []
    sampler = _sampler(E2DTSampler, cfg, rows)
    batch = sampler.sample(buffer, learner, 10, update=0)
    assert len(rows) == 1
    row = rows[0]
    assert tuple(row) == SELECTION_COLUMNS
    assert row["sampler"] == "e2dt" and row["N"] == 40 and row["k"] == round(0.1 * 40) == 4
    assert row["buffer_windows"] == buffer.n_windows == 90
    for key in ("embed_s", "uncertainty_s", "dpp_s", "refresh_s", "sigma", "diversity", "redundancy", "q_mean_Y", "q_mean_pool", "log_det_L"):
        assert isinstance(row[key], float), key
    assert row["uncertainty_s"] > 0 and 0 < row["diversity"] <= 1 and 0 <= row["redundancy"] <= 1
    assert sum(int(c) for c in row["stage_hist_Y"].split(";")) == 4
    assert sum(int(c) for c in row["stage_hist_pool"].split(";")) == 40 and len(row["stage_hist_pool"].split(";")) == N_STAGES
    signals, selected = sampler.last_signals, sampler.last_selected
    assert row["q_mean_Y"] == pytest.approx(float(signals.quality[selected].mean()))
    # the k-DPP picks on the pool's own signals, with σ from the median heuristic
    from methods.selection.joint_kernel import median_bandwidth

    sigma = median_bandwidth(signals.z, max_points=cfg["median_max_points"], rng=np.random.default_rng(0))
    assert sigma > 0 and row["sigma"] == pytest.approx(sigma)  # the pool (40) is under median_max_points: the exact median
    expected = greedy_kdpp_map(signals.z, signals.quality, 4, row["sigma"], cfg["lam"]).indices
    np.testing.assert_array_equal(selected, expected)
    # debiased mixed replay: ⌊ηB⌋ = 7 windows from Y first, weights from debiased_weights
    y = buffer.ids_of(sampler.selected_refs)
    assert set(batch.ids[:7]) <= set(y)
    np.testing.assert_allclose(batch.weights, debiased_weights(batch.ids, y, buffer.n_windows, cfg["eta"]))
    assert batch.weights.mean() == pytest.approx(1.0)


def test_refresh_every_K_updates_and_when_Y_is_evicted():
    cfg = _cfg()
    buffer, learner = _setup(cfg)
    rows = []
    sampler = _sampler(E2DTSampler, cfg, rows)
    for update in range(12):
        sampler.sample(buffer, learner, 10, update)
    assert [r["update"] for r in rows] == [0, 5, 10]
    assert [r["refresh"] for r in rows] == [0, 1, 2]
    # evict every trajectory Y points into: the next batch refreshes although update % K != 0
    small = ReplayBuffer(1, cfg["H"])
    small.add(buffer.entries[0].trajectory)
    sampler.selected_refs = small.refs(np.array([0, 1]))
    small.add(buffer.entries[1].trajectory)
    assert len(small.ids_of(sampler.selected_refs)) == 0
    sampler.sample(small, learner, 10, update=13)
    assert len(rows) == 4 and rows[-1]["update"] == 13 and rows[-1]["N"] == 15  # the whole (small) buffer


def test_is_exponent_zero_keeps_the_mixed_batch_and_weights_it_uniformly():
    batches = {}
    for beta in (1.0, 0.5, 0.0):
        cfg = _cfg(is_exponent=beta)
        buffer, learner = _setup(cfg)
        batches[beta] = _sampler(E2DTSampler, cfg, []).sample(buffer, learner, 10, 0)
    on, half, off = batches[1.0], batches[0.5], batches[0.0]
    assert np.array_equal(on.ids, off.ids) and on.from_selected[:7].all()  # floor(0.7 * 10) draws from Y
    assert np.all(off.weights == 1.0) and not np.allclose(on.weights, 1.0)
    assert on.weights[on.from_selected].max() < on.weights[~on.from_selected].min()  # the debiasing down-weights Y
    # β = 0.5: the square root of the paper's weights, self-normalised
    np.testing.assert_allclose(half.weights, np.sqrt(on.weights) / np.sqrt(on.weights).mean())


def test_importance_weights_key_is_renamed_with_a_pointer_to_is_exponent():
    with pytest.raises(UserError, match="renamed.*is_exponent=0"):
        parse_overrides("e2dt", ["importance_weights=false"])


def test_is_exponent_anneals_linearly_over_the_planned_online_updates():
    sampler = _sampler(E2DTSampler, _cfg(is_exponent=1.0, is_exponent_start=0.4), [])
    sampler.set_schedule(100)
    assert [sampler.exponent(u) for u in (0, 50, 100, 150)] == pytest.approx([0.4, 0.7, 1.0, 1.0])
    fixed = _sampler(E2DTSampler, _cfg(is_exponent=0.3), [])
    fixed.set_schedule(100)
    assert fixed.exponent(0) == fixed.exponent(100) == 0.3


def _first_refresh(cls, cfg, monkeypatch=None, calls=None):
    buffer, learner = _setup(cfg)
    rows = []
    sampler = _sampler(cls, cfg, rows)
    if monkeypatch is not None:

        def recording(z, q, k, sigma, lam, **kw):
            calls.append({"q": np.asarray(q).copy(), "k": k, "sigma": sigma, "lam": lam})
            return greedy_kdpp_map(z, q, k, sigma, lam, **kw)

        monkeypatch.setattr(e2dt_module, "greedy_kdpp_map", recording)
    sampler.sample(buffer, learner, 10, 0)
    return sampler, rows[0]


def test_ablations_differ_from_e2dt_only_in_the_selection_step(monkeypatch):
    cfg = _cfg()
    calls = []
    full, full_row = _first_refresh(E2DTSampler, cfg, monkeypatch, calls)
    quality, quality_row = _first_refresh(QualityOnlySampler, cfg, monkeypatch, calls)
    diverse, diverse_row = _first_refresh(DiversityOnlySampler, cfg, monkeypatch, calls)
    # same seed: same pool, same embeddings, same q for all three
    np.testing.assert_array_equal(full.last_signals.pool, quality.last_signals.pool)
    np.testing.assert_array_equal(full.last_signals.pool, diverse.last_signals.pool)
    np.testing.assert_allclose(full.last_signals.z, quality.last_signals.z)
    np.testing.assert_allclose(full.last_signals.quality, diverse.last_signals.quality)
    q = full.last_signals.quality
    # E²DT: one k-DPP call with q; diversity-only: one with q ≡ 1; quality-only: none
    assert len(calls) == 2
    np.testing.assert_allclose(calls[0]["q"], q)
    np.testing.assert_array_equal(calls[1]["q"], np.ones_like(q))
    assert calls[0]["k"] == calls[1]["k"] == 4 and calls[0]["sigma"] == calls[1]["sigma"]
    # quality-only returns the top-k by q
    np.testing.assert_array_equal(np.sort(quality.last_selected), np.sort(np.argsort(-q, kind="stable")[:4]))
    assert quality.last_signals.quality[quality.last_selected].min() >= np.sort(q)[-4]
    assert {full_row["sampler"], quality_row["sampler"], diverse_row["sampler"]} == {"e2dt", "quality_only", "diversity_only"}
    # all three use the same debiased mixed replay
    for sampler in (full, quality, diverse):
        y = np.sort(full.last_signals.pool[sampler.last_selected])
        batch = sampler.sample(_setup(cfg)[0], None, 10, 1)
        np.testing.assert_allclose(batch.weights, debiased_weights(batch.ids, y, 90, cfg["eta"]))


def test_quality_with_beta_zeta_zero_is_the_rtg_quantile_and_skips_mc_dropout():
    cfg = _cfg(alpha=1.0, beta=0.0, zeta=0.0)
    sampler, row = _first_refresh(E2DTSampler, cfg)
    s = sampler.last_signals
    np.testing.assert_allclose(s.quality, s.rtg_quantile)
    assert s.uncertainty is None and row["uncertainty_s"] == 0.0 and row["uncertainty_mean_Y"] == ""
    only_rarity, _ = _first_refresh(E2DTSampler, _cfg(alpha=0.0, beta=0.0, zeta=1.0))
    np.testing.assert_allclose(only_rarity.last_signals.quality, only_rarity.last_signals.rarity)
    only_u, _ = _first_refresh(E2DTSampler, _cfg(alpha=0.0, beta=1.0, zeta=0.0))
    np.testing.assert_allclose(only_u.last_signals.quality, only_u.last_signals.uncertainty)
    assert only_u.last_signals.uncertainty.max() == pytest.approx(1.0) and only_u.last_signals.uncertainty.min() == 0.0


def test_kmeans_stage_source_labels_the_pool_by_clusters():
    sampler, row = _first_refresh(E2DTSampler, _cfg(stage_source="kmeans", kmeans_stages=4))
    labels = sampler.last_signals.labels
    assert labels.shape == (40,) and 1 < len(np.unique(labels)) <= 4
    assert sum(int(c) for c in row["stage_hist_pool"].split(";")) == 40  # the env-stage histogram is still logged


def test_fixed_sigma_is_used_as_given():
    _, row = _first_refresh(E2DTSampler, _cfg(sigma=0.75))
    assert row["sigma"] == 0.75


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"alpha": 0.5, "beta": 0.5, "zeta": 0.5}, "alpha \\+ beta \\+ zeta must be 1"),
        ({"alpha": 1.2, "beta": -0.2, "zeta": 0.0}, "alpha \\+ beta \\+ zeta must be 1"),
        ({"eta": 1.0}, "eta=1.0 is invalid"),
        ({"stage_source": "oracle"}, "stage_source='oracle' is invalid \\(valid: env, kmeans\\)"),
        ({"sigma": "wide"}, "sigma='wide' is invalid"),
        ({"k_over_n": 0.0}, "k_over_n"),
        ({"mc_passes": 1}, "mc_passes"),
    ],
)
def test_bad_config_is_a_one_line_user_error(overrides, match):
    with pytest.raises(UserError, match=match):
        E2DTSampler.check_config(_cfg(**overrides))


def test_uniform_diagnostics_rows_use_k_uniform_windows_of_a_uniform_pool():
    cfg = _cfg("dt")
    buffer, learner = _setup(cfg)
    rows = []
    sampler = _sampler(UniformSampler, cfg, rows)
    plain = _sampler(UniformSampler, cfg | {"log_selection_diagnostics": False}, [])
    for update in range(11):
        a = sampler.sample(buffer, learner, 10, update)
        b = plain.sample(buffer, learner, 10, update)
        np.testing.assert_array_equal(a.ids, b.ids)  # diagnostics do not change the training batches
        np.testing.assert_allclose(a.weights, 0.1)
    assert [r["update"] for r in rows] == [0, 5, 10]
    assert tuple(rows[0]) == SELECTION_COLUMNS and rows[0]["sampler"] == "uniform" and rows[0]["k"] == 4
    assert rows[0]["q_mean_Y"] == "" and rows[0]["log_det_L"] == ""


def test_dt_selecting_during_pretraining_draws_what_the_default_pretraining_draws():
    """dt's own sampler is the pretraining sampler's uniform draw on another stream, so
    `select_during_pretraining` changes dt's random draws and not their distribution (why issue
    33 item 7 pairs e2dt's variant with dt's default runs instead of running dt's variant)."""
    from methods.dt.sampling.method_table import METHOD_CLASSES
    from methods.dt.sampling.sampler_api import ExperienceSampler

    cfg = _cfg("dt")
    buffer, learner = _setup(cfg)
    assert METHOD_CLASSES["dt"].pretraining_sampler_cls is ExperienceSampler
    own = UniformSampler(cfg, seed=3, n_stages=N_STAGES)
    default = ExperienceSampler(cfg, seed=3, n_stages=N_STAGES, stream="sampler/uniform")
    for update in range(20):
        a, b = own.sample(buffer, learner, 10, update), default.sample(buffer, learner, 10, update)
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_array_equal(a.weights, b.weights)
