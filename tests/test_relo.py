"""ReLo on the DT learner: priorities are the reducible loss (online minus target NLL), sampling
follows p^α, the importance weights are PER's, new windows get the max priority, the target lags."""

import numpy as np
import pytest
import torch
from scipy import stats

from harness.errors import UserError
from methods.dt.replay import BufferChange
from methods.dt.sampling.relo import ReLoSampler, importance_weights, prioritised_probabilities, reducible_loss_priorities
from methods.dt.sampling.selection_record import SELECTION_COLUMNS
from tests.test_e2dt_sampler import N_STAGES, _cfg, _one_torch_thread, _setup  # noqa: F401 - the fixture applies here too


def _relo(cfg, rows=None):
    return ReLoSampler(cfg, seed=1, n_stages=N_STAGES, log_selection=(lambda **r: rows.append(r)) if rows is not None else None)


def test_pure_functions():
    np.testing.assert_allclose(reducible_loss_priorities([3.0, 1.0, 2.0], [1.0, 2.0, 2.0], 1e-3), [2.001, 1e-3, 1e-3])
    p = prioritised_probabilities(np.array([1.0, 4.0, 9.0]), 0.5)
    np.testing.assert_allclose(p, [1 / 6, 2 / 6, 3 / 6])
    w = importance_weights(p, 3, 1.0)
    np.testing.assert_allclose(w, (3 * p) ** -1.0 / ((3 * p) ** -1.0).max())
    np.testing.assert_allclose(importance_weights(p, 3, 0.0), 1.0)


def test_priorities_are_online_minus_target_loss_of_the_sampled_windows():
    cfg = _cfg("relo", relo_tau=0.5)
    buffer, learner = _setup(cfg)
    sampler = _relo(cfg)
    sampler.set_schedule(100)
    sampler.on_buffer_change(buffer, BufferChange(added_windows=buffer.n_windows))
    np.testing.assert_allclose(sampler.priorities, 1.0)
    # make the target differ from the online net
    x = learner.inputs(buffer.windows(np.arange(buffer.n_windows)))
    batch = sampler.sample(buffer, learner, 10, 0)
    for _ in range(20):
        learner.update(x, np.ones(buffer.n_windows))
    before_target = [p.clone() for p in sampler.target.parameters()]
    sampler.after_update(buffer, learner, batch, None, None)
    for t_old, t_new, p in zip(before_target, sampler.target.parameters(), learner.model.parameters(), strict=True):
        torch.testing.assert_close(t_new, 0.5 * t_old + 0.5 * p.detach())
    batch = sampler.sample(buffer, learner, 10, 50)
    windows = buffer.windows(batch.ids)
    online = learner.eval_window_nll(windows)
    target = learner.eval_window_nll(windows, sampler.target)
    assert not np.allclose(online, target)
    np.testing.assert_allclose(sampler.priorities[batch.ids], np.maximum(online - target, 0) + cfg["relo_eps"], rtol=1e-6)
    # PER importance weights at β(50) = 0.4 + 0.6·0.5 = 0.7, self-normalised
    beta = 0.4 + 0.6 * 0.5
    raw = (buffer.n_windows * sampler.last_probabilities) ** -beta
    np.testing.assert_allclose(batch.weights, raw / raw.mean())


def test_sampling_follows_the_priorities_and_new_windows_get_the_max_priority():
    cfg = _cfg("relo")
    buffer, learner = _setup(cfg)
    sampler = _relo(cfg)
    sampler.on_buffer_change(buffer, BufferChange(added_windows=buffer.n_windows))
    pri = np.ones(buffer.n_windows)
    pri[:10] = 9.0  # the first 10 windows are 9^0.6 ≈ 3.7 times as likely
    expected = prioritised_probabilities(pri, cfg["relo_alpha"])
    counts = np.zeros(buffer.n_windows)
    draws = 0
    sampler._ensure(buffer, learner)
    for _ in range(300):
        sampler.priorities = pri.copy()
        ids = sampler.sample(buffer, learner, 20, 1).ids
        np.add.at(counts, ids, 1)
        draws += len(ids)
    assert stats.chisquare(counts, expected * draws).pvalue > 1e-3
    sampler.max_priority = 5.0
    buffer_before = buffer.n_windows
    change = buffer.add(buffer.entries[0].trajectory)
    sampler.on_buffer_change(buffer, change)
    assert len(sampler.priorities) == buffer_before + 15 and (sampler.priorities[-15:] == 5.0).all()


def test_relo_diagnostics_rows_are_its_top_priority_windows():
    cfg = _cfg("relo")
    buffer, learner = _setup(cfg)
    rows = []
    sampler = _relo(cfg, rows)
    sampler.on_buffer_change(buffer, BufferChange(added_windows=buffer.n_windows))
    for update in range(6):
        sampler.sample(buffer, learner, 10, update)
    assert [r["update"] for r in rows] == [0, 5]
    assert tuple(rows[0]) == SELECTION_COLUMNS and rows[0]["sampler"] == "relo" and rows[0]["k"] == 4


def test_bad_relo_config():
    with pytest.raises(UserError, match="relo_tau"):
        ReLoSampler.check_config(_cfg("relo", relo_tau=0.0))
