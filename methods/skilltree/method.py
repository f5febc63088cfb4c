"""SkillTree, top to bottom: (1) offline, the skill model on h-step segments of the shared logs;
(2) online, a soft-tree high-level policy initialised from the prior picks a skill every h env
steps and learns by KL-to-prior discrete SAC on the skills' summed rewards (decoder and prior
frozen); (3) after the budget, a CART tree distils the high-level policy and is evaluated beside it.

Env steps are low-level simulator steps; a skill is cut short where the episode or the budget ends."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch

from harness.errors import UserError
from harness.method_api import Method, TrainContext
from harness.method_config import require_int, require_number
from harness.records.atomic_files import write_text_atomic
from harness.registry import register_method
from methods.obs_normalizer import ObsNormalizer
from methods.skilltree.discrete_sac import Batch, actor_loss, alpha_loss, critic_loss, kl_to_prior
from methods.skilltree.distill import distill, feature_names
from methods.skilltree.policy import SkillPolicy, cart_chooser, greedy_chooser
from methods.skilltree.segments import cut_segments
from methods.skilltree.skill_model import SkillModel, mlp

TREE_FILE = "distilled_tree.txt"


@register_method("skilltree")
class SkillTree(Method):
    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        for key in ("h", "n_skills", "code_dim", "hidden", "layers", "prior_depth", "skill_batch_size", "batch_size", "updates_per_skill", "distill_depth", "distill_states", "log_every"):
            require_int(config, key, 1)
        require_int(config, "n_skills", 2)
        require_int(config, "learning_starts", 1)
        require_int(config, "restart_every", 0)
        for key in ("skill_lr", "policy_lr", "q_lr", "alpha_lr", "init_alpha"):
            require_number(config, key, 0.0, low_open=True)
        for key in ("commitment", "target_kl"):
            require_number(config, key, 0.0)
        require_number(config, "gamma", 0.0, 1.0)
        require_number(config, "tau", 0.0, 1.0, low_open=True)
        require_number(config, "distill_heldout", 0.0, 1.0, high_open=True)

    def train(self, ctx: TrainContext) -> None:
        cfg, info, device = ctx.config, ctx.task_info, ctx.device
        if info.image_shape is not None:
            raise UserError(f"method skilltree takes state observations; task {info.name!r} has image observations (valid: a state task)")
        h, n_skills = int(cfg["h"]), int(cfg["n_skills"])
        rng = np.random.default_rng(ctx.spec.seed)
        torch.manual_seed(ctx.spec.seed)
        normalizer = ObsNormalizer.from_dataset(ctx.dataset)
        segments = cut_segments(ctx.dataset.trajectories, h)
        seg_obs = torch.as_tensor(normalizer(segments.observations), device=device)
        seg_act = torch.as_tensor(segments.actions, device=device)

        model = SkillModel(info.obs_dim, info.act_dim, n_skills, int(cfg["code_dim"]), int(cfg["hidden"]), int(cfg["layers"]), int(cfg["prior_depth"])).to(device)
        model_optim = torch.optim.Adam(model.parameters(), lr=float(cfg["skill_lr"]))
        high = copy.deepcopy(model.prior)  # pi_h, initialised from the prior when the offline phase ends
        q1, q2 = (mlp(info.obs_dim, n_skills, int(cfg["hidden"]), int(cfg["layers"])).to(device) for _ in range(2))
        q1_target, q2_target = copy.deepcopy(q1), copy.deepcopy(q2)
        q_optim = torch.optim.Adam([*q1.parameters(), *q2.parameters()], lr=float(cfg["q_lr"]))
        policy_optim = torch.optim.Adam(high.parameters(), lr=float(cfg["policy_lr"]))
        log_alpha = torch.tensor(float(np.log(cfg["init_alpha"])), device=device, requires_grad=True)
        alpha_optim = torch.optim.Adam([log_alpha], lr=float(cfg["alpha_lr"]))
        capacity = ctx.budget.online_steps  # at most one skill transition per env step
        buffer = {
            "obs": np.zeros((capacity, info.obs_dim), np.float32),
            "skill": np.zeros(capacity, np.int64),
            "reward": np.zeros(capacity, np.float32),
            "next_obs": np.zeros((capacity, info.obs_dim), np.float32),
            "done": np.zeros(capacity, np.float32),
        }
        progress = {"transitions": 0, "updates": 0, "high_initialised": False, "distilled": False, "usage": np.zeros(n_skills, np.int64)}
        nets = {"model": model, "high": high, "q1": q1, "q2": q2, "q1_target": q1_target, "q2_target": q2_target}
        optims = {"model": model_optim, "q": q_optim, "policy": policy_optim, "alpha": alpha_optim}

        saved = ctx.load_checkpoint()
        if saved is not None:
            for name, net in nets.items():
                net.load_state_dict(saved["nets"][name])
            for name, optim in optims.items():
                optim.load_state_dict(saved["optims"][name])
            with torch.no_grad():
                log_alpha.copy_(saved["log_alpha"])
            rng.bit_generator.state = saved["rng"]
            buffer, progress = saved["buffer"], saved["progress"]
        elif ctx.budget.offline_steps > 0:  # codes start at distinct encoder outputs
            pick = rng.choice(len(segments), size=min(len(segments), 1024), replace=False)
            with torch.no_grad():
                model.vq.init_from(model.encode(seg_obs[pick], seg_act[pick]), torch.Generator().manual_seed(ctx.spec.seed))

        def state() -> dict[str, Any]:
            return {
                "nets": {name: net.state_dict() for name, net in nets.items()},
                "optims": {name: optim.state_dict() for name, optim in optims.items()},
                "log_alpha": log_alpha.detach().clone(),
                "rng": rng.bit_generator.state,
                "buffer": buffer,
                "progress": progress,
            }

        # (1) offline: the skill model
        while ctx.offline_step < ctx.budget.offline_steps:
            idx = torch.as_tensor(rng.integers(0, len(segments), size=int(cfg["skill_batch_size"])), device=device)
            losses = model.losses(seg_obs[idx], seg_act[idx], float(cfg["commitment"]))
            model_optim.zero_grad()
            losses.total.backward()
            model_optim.step()
            step = ctx.offline_step + 1
            with torch.no_grad():
                z_e = model.encode(seg_obs[idx], seg_act[idx])
                progress["usage"] += np.bincount(model.vq.nearest(z_e).cpu().numpy(), minlength=n_skills)
                restart_every = int(cfg["restart_every"])
                if restart_every and step % restart_every == 0 and step < ctx.budget.offline_steps:
                    dead = np.flatnonzero(progress["usage"] == 0)
                    if len(dead):  # an unused code is re-seeded at an encoder output of the batch
                        model.vq.codebook[torch.as_tensor(dead)] = z_e[torch.as_tensor(rng.choice(len(z_e), size=len(dead)))]
                    progress["usage"][:] = 0
            ctx.report_offline(step)
            if step % int(cfg["log_every"]) == 0 or step == ctx.budget.offline_steps:
                ctx.log_train(
                    phase="offline",
                    step=step,
                    loss=losses.total.item(),
                    reconstruction=losses.reconstruction.item(),
                    codebook=losses.codebook.item(),
                    commitment=losses.commitment.item(),
                    prior_nll=losses.prior_nll.item(),
                    perplexity=losses.perplexity.item(),
                )
            if ctx.checkpoint_due():
                ctx.save_checkpoint(state())

        # (2) online: the high-level policy; the skill model is frozen
        model.requires_grad_(False)
        if not progress["high_initialised"]:
            high.load_state_dict(model.prior.state_dict())
            progress["high_initialised"] = True
        norm = normalizer.torch
        soft_policy = SkillPolicy(greedy_chooser(high, normalizer, device), model, normalizer, h, device)
        ctx.evaluate_if_due(soft_policy)
        ctx.save_checkpoint(state())

        def update() -> dict[str, float]:
            idx = rng.integers(0, progress["transitions"], size=int(cfg["batch_size"]))
            b = Batch(*(torch.as_tensor(buffer[key][idx], device=device) for key in ("obs", "skill", "reward", "next_obs", "done")))
            obs, next_obs = norm(b.obs), norm(b.next_obs)
            alpha = log_alpha.exp().item()
            with torch.no_grad():
                next_q = torch.min(q1_target(next_obs), q2_target(next_obs))
                next_log_pi, next_log_prior = high(next_obs), model.prior(next_obs)
            q_loss = critic_loss(q1(obs), q2(obs), b, next_log_pi, next_log_prior, next_q, alpha, float(cfg["gamma"]))
            q_optim.zero_grad()
            q_loss.backward()
            q_optim.step()
            log_pi, log_prior = high(obs), model.prior(obs)
            with torch.no_grad():
                q_min = torch.min(q1(obs), q2(obs))
            pi_loss = actor_loss(log_pi, log_prior, q_min, alpha)
            policy_optim.zero_grad()
            pi_loss.backward()
            policy_optim.step()
            kl = kl_to_prior(log_pi.detach(), log_prior)
            a_loss = alpha_loss(log_alpha, kl, float(cfg["target_kl"]))
            alpha_optim.zero_grad()
            a_loss.backward()
            alpha_optim.step()
            with torch.no_grad():
                for net, target in ((q1, q1_target), (q2, q2_target)):
                    for p, tp in zip(net.parameters(), target.parameters(), strict=True):
                        tp.lerp_(p, float(cfg["tau"]))
            progress["updates"] += 1
            return {"q_loss": q_loss.item(), "pi_loss": pi_loss.item(), "kl": kl.mean().item(), "alpha": log_alpha.exp().item()}

        env = ctx.make_env()
        while ctx.online_steps_left > 0:
            obs, step_info = env.reset()
            episode_return, success, length, done, stats = 0.0, False, 0, False, []
            while not done and ctx.online_steps_left > 0:
                start = obs
                with torch.no_grad():
                    probs = high(norm(torch.as_tensor(start[None], device=device))).exp()[0].cpu().numpy().astype(np.float64)
                skill = int(rng.choice(n_skills, p=probs / probs.sum()))
                skill_reward, terminated = 0.0, False
                for _ in range(h):
                    if done or ctx.online_steps_left == 0:
                        break
                    with torch.no_grad():
                        action = model.skill_action(norm(torch.as_tensor(obs[None], device=device)), torch.tensor([skill], device=device))[0].cpu().numpy()
                    obs, reward, terminated, truncated, step_info = env.step(action.astype(np.float32))
                    skill_reward += float(reward)
                    success |= bool(step_info["success"])
                    length += 1
                    done = terminated or truncated
                i = progress["transitions"]
                buffer["obs"][i], buffer["skill"][i], buffer["reward"][i], buffer["next_obs"][i], buffer["done"][i] = start, skill, skill_reward, obs, float(terminated)
                progress["transitions"] += 1
                episode_return += skill_reward
                if progress["transitions"] >= int(cfg["learning_starts"]):
                    stats += [update() for _ in range(int(cfg["updates_per_skill"]))]
            mean = {key: float(np.mean([s[key] for s in stats])) if stats else float("nan") for key in ("q_loss", "pi_loss", "kl", "alpha")}
            ctx.log_train(
                phase="online",
                step=ctx.offline_step,
                updates=progress["updates"],
                transitions=progress["transitions"],
                episode_return=episode_return,
                episode_success=float(success),
                episode_length=length,
                **mean,
            )
            ctx.evaluate_if_due(soft_policy)
            if ctx.checkpoint_due() or ctx.online_steps_left == 0:
                ctx.save_checkpoint(state())

        # (3) distillation: CART on states labelled with the soft policy's greedy skill
        if not progress["distilled"]:
            online_states = buffer["obs"][: progress["transitions"]]
            extra = max(0, int(cfg["distill_states"]) - len(online_states))
            logged = segments.observations[rng.choice(len(segments), size=min(extra, len(segments)), replace=False), 0]
            states = np.concatenate([online_states, logged])[: int(cfg["distill_states"])]
            with torch.no_grad():
                labels = high(norm(torch.as_tensor(states, device=device))).argmax(dim=-1).cpu().numpy()
            result = distill(states.astype(np.float64), labels, int(cfg["distill_depth"]), float(cfg["distill_heldout"]), ctx.spec.seed)
            write_text_atomic(ctx.folder.path / TREE_FILE, result.text(feature_names(env, info.obs_dim)))
            tree_policy = SkillPolicy(cart_chooser(result.tree), model, normalizer, h, device)
            ctx.evaluate_variant(
                "distilled",
                tree_policy,
                agreement_heldout=result.heldout_agreement,
                agreement_train=result.train_agreement,
                distill_states=len(states),
                tree_depth=int(result.tree.get_depth()),
                tree_leaves=int(result.tree.get_n_leaves()),
            )
            progress["distilled"] = True
            ctx.save_checkpoint(state())
