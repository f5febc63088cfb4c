"""SkillTree's parts with known answers (VQ, soft tree, KL-to-prior discrete SAC, CART distillation),
its skill model on lift's smoke logs, and `harness run --method skilltree --task lift --budget smoke`
end to end with the distilled tree recorded beside the soft policy."""

import json

import numpy as np
import pandas as pd
import pytest
import torch

from harness.protocol.budget import get_budget
from harness.registry import get_task
from harness.runner import load_run_dataset
from methods.obs_normalizer import ObsNormalizer
from methods.skilltree.discrete_sac import Batch, actor_loss, alpha_loss, critic_loss, kl_to_prior
from methods.skilltree.distill import distill
from methods.skilltree.segments import cut_segments
from methods.skilltree.skill_model import SkillModel
from methods.skilltree.soft_tree import SoftDecisionTree
from methods.skilltree.vq import VectorQuantizer
from tests.cli_helpers import harness

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_vq_picks_the_nearest_code_and_the_straight_through_gradient_reaches_the_encoder():
    vq = VectorQuantizer(3, 2)
    with torch.no_grad():
        vq.codebook.copy_(torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 5.0]]))
    encoder = torch.nn.Linear(2, 2)
    with torch.no_grad():
        encoder.weight.copy_(torch.eye(2))
        encoder.bias.zero_()
    z_e = encoder(torch.tensor([[0.9, 0.2], [0.1, -0.1], [0.3, 4.0]]))
    q = vq(z_e)
    assert q.codes.tolist() == [1, 0, 2]
    assert torch.allclose(q.z_q, vq.codebook[q.codes])
    (q.z_q * torch.tensor([1.0, 2.0])).sum().backward()  # d/dz_q passes to z_e unchanged
    assert torch.allclose(encoder.bias.grad, torch.tensor([3.0, 6.0]))
    assert torch.isclose(q.perplexity, torch.tensor(3.0))  # three codes used once each


def test_the_soft_tree_outputs_a_distribution_and_its_routing_is_differentiable():
    torch.manual_seed(0)
    tree = SoftDecisionTree(obs_dim=3, n_classes=5, depth=3)
    obs = torch.randn(7, 3)
    assert torch.allclose(tree.leaf_probs(obs).sum(dim=1), torch.ones(7))
    log_p = tree(obs)
    assert log_p.shape == (7, 5) and torch.allclose(log_p.exp().sum(dim=1), torch.ones(7), atol=1e-5)
    log_p[:, 0].sum().backward()
    assert tree.inner.weight.grad.abs().sum() > 0 and tree.leaf_logits.grad.abs().sum() > 0
    # sharp routing on obs[0] > 0 sends a state to the right leaf, whose distribution is then the output
    hard = SoftDecisionTree(obs_dim=1, n_classes=2, depth=1)
    with torch.no_grad():
        hard.inner.weight.fill_(100.0)
        hard.inner.bias.zero_()
        hard.leaf_logits.copy_(torch.tensor([[5.0, -5.0], [-5.0, 5.0]]))
    assert hard(torch.tensor([[-1.0], [1.0]])).argmax(dim=1).tolist() == [0, 1]


def test_kl_regularised_discrete_sac_learns_the_prior_tilted_policy_on_a_bandit():
    """One state, three skills, rewards r, gamma = 0: Q -> r and, at a fixed alpha, the policy ->
    p(k) exp(r_k / alpha) / Z, the maximiser of E_pi[r] - alpha KL(pi || p)."""
    torch.manual_seed(0)
    rewards = torch.tensor([1.0, 0.0, 0.5])
    prior = torch.log(torch.tensor([[0.2, 0.5, 0.3]]))
    q1, q2 = (torch.zeros(1, 3, requires_grad=True) for _ in range(2))
    logits = torch.zeros(1, 3, requires_grad=True)
    alpha = 0.5
    q_opt, pi_opt = torch.optim.Adam([q1, q2], lr=0.05), torch.optim.Adam([logits], lr=0.05)
    for _ in range(1500):
        skill = torch.randint(0, 3, (32,))
        batch = Batch(torch.zeros(32, 1), skill, rewards[skill], torch.zeros(32, 1), torch.zeros(32))
        log_pi = torch.log_softmax(logits, -1).expand(32, 3)
        loss = critic_loss(q1.expand(32, 3), q2.expand(32, 3), batch, log_pi.detach(), prior.expand(32, 3), torch.zeros(32, 3), alpha, gamma=0.0)
        q_opt.zero_grad()
        loss.backward()
        q_opt.step()
        pi = actor_loss(torch.log_softmax(logits, -1), prior, torch.min(q1, q2), alpha)
        pi_opt.zero_grad()
        pi.backward()
        pi_opt.step()
    assert torch.allclose(q1.detach()[0], rewards, atol=0.05)
    expected = torch.softmax(prior[0] + rewards / alpha, -1)
    assert torch.allclose(torch.softmax(logits.detach()[0], -1), expected, atol=0.02)
    # the temperature rises while the KL exceeds its target and falls below it
    log_alpha = torch.zeros((), requires_grad=True)
    kl = kl_to_prior(torch.log_softmax(logits.detach(), -1), prior)
    alpha_loss(log_alpha, kl, target_kl=float(kl) - 0.1).backward()
    assert log_alpha.grad < 0  # gradient descent raises log alpha
    log_alpha.grad = None
    alpha_loss(log_alpha, kl, target_kl=float(kl) + 0.1).backward()
    assert log_alpha.grad > 0


def test_cart_distillation_recovers_an_axis_aligned_soft_tree_on_held_out_states():
    torch.manual_seed(0)
    tree = SoftDecisionTree(obs_dim=4, n_classes=4, depth=2)
    with torch.no_grad():  # sharp axis-aligned splits: root on x0 > 0.2, its children on x1 and x2
        tree.inner.weight.zero_()
        tree.inner.weight[0, 0], tree.inner.weight[1, 1], tree.inner.weight[2, 2] = 200.0, 200.0, 200.0
        tree.inner.bias.copy_(torch.tensor([-40.0, 0.0, 60.0]))
        tree.leaf_logits.copy_(10.0 * torch.eye(4))
    states = np.random.default_rng(0).uniform(-1, 1, size=(2000, 4))
    labels = tree(torch.as_tensor(states, dtype=torch.float32)).argmax(dim=1).numpy()
    result = distill(states, labels, max_depth=6, heldout_fraction=0.25, seed=0)
    assert result.heldout_states == 500 and result.train_states == 1500
    assert result.heldout_agreement > 0.98
    text = result.text(["x0", "x1", "x2", "x3"])
    assert "x0 <= 0.2" in text and "x3" not in text  # the root split it found is the soft tree's
    shallow = distill(states, labels, max_depth=1, heldout_fraction=0.25, seed=0)
    assert shallow.heldout_agreement < 0.8  # one split cannot express three


@pytest.fixture(scope="module")
def lift_smoke(tmp_path_factory):
    """`harness run --method skilltree --task lift --budget smoke` (which also makes lift's smoke logs)."""
    root = tmp_path_factory.mktemp("skilltree_lift")
    results, data = root / "results", root / "data"
    proc = harness("run", "--method", "skilltree", "--task", "lift", "--budget", "smoke", "--device", "cpu", "--results", str(results), "--data-dir", str(data), env={"HARNESS_TORCH_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return results / "smoke" / "lift" / "skilltree" / "default" / "seed0", data


def test_harness_run_skilltree_on_lift_records_the_distilled_tree_beside_the_soft_policy(lift_smoke):
    folder, _ = lift_smoke
    evals = pd.read_csv(folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["final_success_once"] == evals["success_once"].iloc[-1]  # the headline is the soft policy's
    distilled = summary["variants"]["distilled"]
    assert distilled["episodes"] == 2 and 0.0 <= distilled["success_once"] <= 1.0
    assert 0.0 <= distilled["agreement_heldout"] <= 1.0 and distilled["tree_depth"] <= 3
    assert len(pd.read_csv(folder / "variants.csv")) == 1
    assert "class:" in (folder / "distilled_tree.txt").read_text()
    online = pd.read_csv(folder / "train.csv").query("phase == 'online'")
    assert online["transitions"].iloc[-1] == 8  # 80 env steps in skills of h = 10


def test_the_skill_model_uses_its_codebook_and_reconstructs_the_expert_on_lift_logs(lift_smoke):
    _, data = lift_smoke
    dataset = load_run_dataset(get_task("lift"), get_budget("smoke"), data, None)
    torch.manual_seed(0)
    normalizer = ObsNormalizer.from_dataset(dataset)
    segments = cut_segments(dataset.trajectories, 10)
    obs, act = torch.as_tensor(normalizer(segments.observations)), torch.as_tensor(segments.actions)
    model = SkillModel(dataset.obs_dim, dataset.act_dim, n_skills=8, code_dim=8, hidden=64, layers=2, prior_depth=3)
    with torch.no_grad():
        model.vq.init_from(model.encode(obs, act), torch.Generator().manual_seed(0))
    optim = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(300):
        idx = torch.randint(0, len(obs), (64,))
        losses = model.losses(obs[idx], act[idx], commitment=0.25)
        optim.zero_grad()
        losses.total.backward()
        optim.step()
    with torch.no_grad():
        q = model.vq(model.encode(obs, act))
        assert q.perplexity > 1.5  # more than one skill in use over every segment
        expert = [i for i, t in enumerate(dataset.trajectories) if t.quality == "expert"]
        expert_segments = cut_segments([dataset.trajectories[i] for i in expert], 10)
        e_obs, e_act = torch.as_tensor(normalizer(expert_segments.observations)), torch.as_tensor(expert_segments.actions)
        z_q = model.vq(model.encode(e_obs, e_act)).z_q[:, None].expand(-1, 10, -1)
        decoder_mse = float(((model.decode(e_obs, z_q) - e_act) ** 2).mean())
        mean_action_mse = float(((e_act - e_act.reshape(-1, e_act.shape[-1]).mean(0)) ** 2).mean())
    assert decoder_mse < 0.5 * mean_action_mse


def test_skilltree_records_fill_the_papers_skilltree_row_with_the_distilled_policy_beside_it(tmp_path):
    from harness.records.atomic_files import write_json_atomic
    from harness.report.build import ReportOptions, build_report
    from tests.test_report_helpers import write_run

    soft, tree = [0.4, 0.6, 0.5], [0.3, 0.3, 0.3]
    results = tmp_path / "results"
    for seed, (s, t) in enumerate(zip(soft, tree, strict=True)):
        folder = write_run(results, "skilltree", "nut_assembly", seed, (0.1, 0.2, s))
        write_json_atomic(folder.summary_file, {"headline": "final_success_once", "final_success_once": s, "evaluations": 3, "variants": {"distilled": {"success_once": t, "agreement_heldout": 0.9}}})
    write_run(results, "dt", "nut_assembly", 0, (0.0, 0.1, 0.2))
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=200))
    text = report.files["tables/table1_robosuite.md"].decode()
    row = next(line for line in text.splitlines() if line.startswith("| SkillTree |"))
    assert row.split("|")[3].strip().startswith("**50.0 [")  # NutAsm: the soft policy's mean, the best: bold
    assert "SkillTree, distilled policy (summary.json variants; its row is the headline policy): NutAsm 30.0 [30.0, 30.0] (n=3)." in text
    assert r"SkillTree, distilled policy" in report.files["tables/table1_robosuite.tex"].decode()
    csv_text = report.files["results.csv"].decode()
    assert "table1_robosuite,nut_assembly,skilltree,,success_pct_distilled,,30" in csv_text


def test_kill_9_before_the_distillation_resumes_to_the_records_of_an_uninterrupted_run(tmp_path):
    """A real kill -9 right after the last soft-policy evaluation (before its checkpoint and the
    distillation): the resumed run redoes the last episode and distils to the same tree and numbers."""
    from tests.crash_helpers import killable_harness

    env = {"HARNESS_TORCH_THREADS": "1", "HARNESS_CHECKPOINT_EVERY_S": "0"}
    data = tmp_path / "data"

    def run(results, kill=""):
        args = ("run", "--method", "skilltree", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--workers", "1", "--results", str(results), "--data-dir", str(data))
        return killable_harness(*args, kill=kill, env=env), results / "smoke" / "toy_reach" / "skilltree" / "default" / "seed0"

    done, reference = run(tmp_path / "reference")
    assert done.returncode == 0, done.stderr + done.stdout
    killed, folder = run(tmp_path / "results", kill="evaluation:3")
    assert killed.returncode == -9, killed.stderr + killed.stdout
    assert not (folder / "variants.csv").exists() and not (folder / "summary.json").exists()
    resumed, folder = run(tmp_path / "results")
    assert resumed.returncode == 0, resumed.stderr + resumed.stdout
    assert len(json.loads((folder / "status.json").read_text())["resumed_at"]) == 1
    timings = ["wall_s", "eval_wall_s"]
    for name in ("eval", "train", "variants"):
        expected, got = (pd.read_csv(f / f"{name}.csv").drop(columns=timings, errors="ignore") for f in (reference, folder))
        pd.testing.assert_frame_equal(expected, got, obj=f"{name}.csv")
    assert (folder / "distilled_tree.txt").read_text() == (reference / "distilled_tree.txt").read_text()
