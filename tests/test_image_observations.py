"""Image observations (`--obs-mode rgbd`): the CNN encoder in front of the DT and BC, the
obs-mode option of the CLI, and end-to-end runs on the toy task seen through a picture
(tests/toy_task.py, `toy_reach_rgbd`; ManiSkill's own rgbd runs are in test_tasks_maniskill)."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from harness.errors import UserError
from harness.jobs import expand_jobs
from harness.protocol.spec import RunSpec
from harness.runner import run_one
from methods.dt.model import DecisionTransformer, DTShape
from methods.obs_encoder import ImageObsEncoder, image_size, make_obs_encoder
from methods.obs_normalizer import ObsNormalizer
from tests.toy_task import TOY_IMAGE_SHAPE

IMAGE = (4, 128, 128)


def test_encoder_is_linear_for_vectors_and_a_cnn_for_images():
    assert isinstance(make_obs_encoder(10, None, 16), torch.nn.Linear)
    encoder = make_obs_encoder(29 + math.prod(IMAGE), IMAGE, 64)
    assert isinstance(encoder, ImageObsEncoder) and encoder.proprio_dim == 29
    obs = torch.rand(3, 5, 29 + math.prod(IMAGE))
    assert encoder(obs).shape == (3, 5, 64)
    assert image_size(IMAGE) == 65536 and image_size(None) == 0
    with pytest.raises(ValueError, match="cannot hold an image"):
        ImageObsEncoder(100, IMAGE, 8)


def test_encoder_reads_the_pixels_and_the_proprioception():
    torch.manual_seed(0)
    encoder = ImageObsEncoder(2 + math.prod(TOY_IMAGE_SHAPE), TOY_IMAGE_SHAPE, 8)
    obs = torch.rand(4, 2 + math.prod(TOY_IMAGE_SHAPE))
    base = encoder(obs)
    pixels, proprio = obs.clone(), obs.clone()
    pixels[:, 2:] = torch.rand_like(pixels[:, 2:])
    proprio[:, :2] += 1.0
    assert not torch.allclose(encoder(pixels), base) and not torch.allclose(encoder(proprio), base)
    encoder(obs).sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in encoder.cnn.parameters())


def test_dt_embeds_image_states_through_the_cnn_and_its_hidden_state_sees_the_image():
    torch.manual_seed(0)
    obs_dim = 2 + math.prod(TOY_IMAGE_SHAPE)
    model = DecisionTransformer(DTShape(obs_dim=obs_dim, act_dim=2, context=4, max_timestep=10, embed_dim=16, n_layers=1, image_shape=TOY_IMAGE_SHAPE)).eval()
    assert isinstance(model.embed_state, ImageObsEncoder)
    rtg, actions, steps = torch.zeros(2, 4, 1), torch.zeros(2, 4, 2), torch.arange(4).repeat(2, 1)
    states = torch.rand(2, 4, obs_dim)
    out = model(rtg, states, actions, steps)
    assert out.hidden.shape == (2, 4, 16) and out.mu.shape == (2, 4, 2)
    changed = states.clone()
    changed[:, :, 2:] = torch.rand_like(changed[:, :, 2:])
    assert not torch.allclose(model(rtg, changed, actions, steps).hidden, out.hidden)


def test_normaliser_leaves_pixels_alone():
    class Data:
        obs_dim = 5
        trajectories = [type("T", (), {"observations": np.arange(20, dtype=np.float32).reshape(4, 5) * 3.0})()]

    norm = ObsNormalizer.from_dataset(Data(), image_size=3)
    assert np.allclose(norm.mean[2:], 0) and np.allclose(norm.std[2:], 1)
    assert norm.mean[0] == pytest.approx(22.5) and norm.std[0] > 1


def test_obs_mode_picks_the_task_variant_and_rejects_unknown_modes():
    specs = expand_jobs("dt", "toy_reach", "0", "smoke", [], obs_mode="rgbd")
    assert [s.task for s in specs] == ["toy_reach_rgbd"] and specs[0].run_id == "smoke/toy_reach_rgbd/dt/default/seed0"
    assert [s.task for s in expand_jobs("dt", "toy_reach_rgbd", "0", "smoke", [], obs_mode="state")] == ["toy_reach"]
    with pytest.raises(UserError, match=r"task 'lift' has no observation mode 'rgbd' \(valid: state\)"):
        expand_jobs("dt", "lift", "0", "smoke", [], obs_mode="rgbd")


@pytest.mark.parametrize("method", ["bc", "dt", "e2dt", "sac"])
def test_methods_run_end_to_end_on_image_observations(tmp_path, monkeypatch, method):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    outcome = run_one(RunSpec(method, "toy_reach_rgbd", 0, "smoke"), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)
    assert outcome.state == "done"
    evals = pd.read_csv(outcome.folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]
    if method == "e2dt":
        selection = pd.read_csv(outcome.folder / "selection.csv", keep_default_na=False)
        assert len(selection) == 4 and (selection["diversity"].astype(float) > 0).all()


def test_bench_encoder_times_both_modes():
    from benchmarks.encoder import run

    lines: list[str] = []
    rows = run(console_print=lines.append, budget="smoke", repeats=1)
    assert [r["mode"] for r in rows] == ["state", "rgbd"] and all(r["update_ms"] > 0 and r["act_ms"] > 0 for r in rows)
    assert rows[1]["params"] > rows[0]["params"] and len(lines) == 4


def test_sac_puts_the_cnn_in_front_of_actor_and_critic(tmp_path, monkeypatch):
    from harness.records.checkpoint_file import load_checkpoint_file

    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")
    outcome = run_one(RunSpec("sac", "toy_reach_rgbd", 1, "smoke"), tmp_path / "results", tmp_path / "data", device="cpu", show_progress=False)
    assert outcome.state == "done"
    saved = sorted((outcome.folder / "checkpoints").glob("sb3_model-*.pt"))[-1]
    policy = load_checkpoint_file(saved)["parameters"]["policy"]  # the saved SACPolicy's state dict
    for part in ("actor", "critic"):  # ImageFeatures' CNN (4-d conv weights) in front of each
        assert any(name.startswith(f"{part}.features_extractor.encoder.") and weight.dim() == 4 for name, weight in policy.items()), part
