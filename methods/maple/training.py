"""One `maple` run: hybrid SAC over the primitive library, driven through the harness protocol.

    1. the env's primitive view (`ctx.primitive_view`) sizes the library and the parameter heads;
    2. the shared offline logs enter the replay as atomic-primitive transitions (config
       `offline_logs: atomic`; `none` leaves them out) and `budget.offline_steps` gradient steps
       are taken on that replay, the same meaning the offline budget has for `sac`;
    3. the evaluation at env step 0 (the harness evaluator drives `MaplePolicy`, which runs the
       deterministic primitive choice as low-level actions);
    4. online: episodes of primitives on `ctx.make_env()`. Every low-level step a primitive takes
       is one env step of the budget (a 15-step reach spends 15); a primitive is cut where the
       budget ends. After a primitive of L steps the learner takes L * updates_per_env_step
       gradient steps (fractions carried), so compute per env step matches `sac`'s.

A primitive's reward is `reward_scale * r - affordance_penalty * (1 - score)`: r is the task's
shaped reward after the primitive's last low-level step (`primitive_reward: last`, MAPLE's), the
sum of its low-level steps' rewards (`sum`), or their discounted sum r_0 + g r_1 + ... + g^(n-1)
r_(n-1) with the next state discounted by g^n (`smdp`: the semi-MDP return, g = gamma per
low-level step, so a primitive's value does not depend on how many steps it takes; the default),
score its affordance
(methods/maple/affordance.py) at the keypoints read when it starts. Episodes end at the task's
horizon (truncation: bootstrapped). Per evaluation, selection.csv gets the primitive usage
histogram of the evaluation episodes (`eval_<primitive>`, fractions of the primitives chosen)
and of the training primitives since the previous evaluation (`train_<primitive>`).

Checkpoints only between episodes: networks, optimisers, temperatures, replay and the update
credit; a resumed run starts the next episode with the reset seed it would have had.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from harness.method_api import TrainContext
from harness.primitive_view import PrimitiveView
from harness.protocol.rng_state import capture_rng_state, restore_rng_state
from methods.maple.affordance import affordance_score
from methods.maple.hybrid_sac import HybridSAC
from methods.maple.primitives import OPEN, PRIMITIVES, PrimitiveLibrary, atomic_params
from methods.maple.replay import PrimitiveReplay

ATOMIC = PRIMITIVES.index("atomic")
NAN_LOSSES = {"critic_loss": math.nan, "actor_loss": math.nan, "alpha_task": math.nan, "alpha_param": math.nan, "task_entropy": math.nan}


class MaplePolicy:
    """The evaluator's policy: deterministic primitive choice (argmax k, tanh of the mean), run
    as low-level actions; counts the primitives it chooses."""

    def __init__(self, agent: HybridSAC, library: PrimitiveLibrary, device: str) -> None:
        self.agent, self.library, self.device = agent, library, device
        self.counts = np.zeros(len(PRIMITIVES), np.int64)
        self.reset()

    def reset(self) -> None:
        self.run: Any = None
        self.gripper = OPEN

    def act(self, obs: np.ndarray) -> np.ndarray:
        action = self.run.next_action(obs) if self.run is not None else None
        if action is None:
            if self.run is not None:
                self.gripper = self.run.gripper
            k, params = self.agent.actor.act(torch.as_tensor(obs, dtype=torch.float32, device=self.device), deterministic=True)
            self.counts[k] += 1
            self.run = self.library.start(PRIMITIVES[k], params, obs, self.gripper)
            action = self.run.next_action(obs)
        return action


def histogram(counts: np.ndarray, prefix: str) -> dict[str, float]:
    total = max(int(counts.sum()), 1)
    return {f"{prefix}_{name}": round(float(c) / total, 4) for name, c in zip(PRIMITIVES, counts, strict=True)}


def add_offline_logs(replay: PrimitiveReplay, ctx: TrainContext, view: PrimitiveView, param_dim: int, reward_scale: float, gamma: float) -> int:
    """Each logged low-level step (s, a, r, s') as an atomic primitive (no affordance penalty);
    the last step of a logged episode has no stored next observation and is left out."""
    added = 0
    for traj in ctx.dataset.trajectories:
        for t in range(len(traj) - 1):
            replay.add(traj.observations[t], ATOMIC, atomic_params(view, traj.actions[t], param_dim), reward_scale * float(traj.rewards[t]), traj.observations[t + 1], False, gamma)
            added += 1
    return added


class MapleRun:
    def __init__(self, ctx: TrainContext) -> None:
        self.ctx, self.cfg = ctx, ctx.config
        self.env = ctx.make_env()
        self.view = ctx.primitive_view(self.env)
        self.library = PrimitiveLibrary(self.view)
        self.masks = self.library.masks()
        obs_dim = ctx.task_info.obs_dim
        self.agent = HybridSAC(obs_dim, self.masks, self.cfg, ctx.device)
        capacity = ctx.dataset.transitions + ctx.budget.online_steps + 1
        self.replay = PrimitiveReplay(capacity, obs_dim, self.library.param_dim, float(self.cfg["gamma"]))
        self.policy = MaplePolicy(self.agent, self.library, ctx.device)
        self.primitives_done = 0
        self.update_credit = 0.0
        self.train_counts = np.zeros(len(PRIMITIVES), np.int64)
        self.last_losses = dict(NAN_LOSSES)

    # -- state ---------------------------------------------------------------------------
    def state(self, phase: str) -> dict[str, Any]:
        return {
            "phase": phase,
            "agent": self.agent.state_dict(),
            "replay": self.replay.state_dict(),
            "primitives_done": self.primitives_done,
            "update_credit": self.update_credit,
            "train_counts": self.train_counts.copy(),
        }

    def restore(self, saved: dict[str, Any]) -> None:
        self.agent.load_state_dict(saved["agent"])
        self.replay.load_state_dict(saved["replay"])
        self.primitives_done = int(saved["primitives_done"])
        self.update_credit = float(saved["update_credit"])
        self.train_counts = np.asarray(saved["train_counts"], np.int64).copy()

    def save(self, phase: str) -> None:
        self.ctx.save_checkpoint(self.state(phase))

    # -- learning ------------------------------------------------------------------------
    def updates(self, n: int) -> None:
        batch_size = int(self.cfg["batch_size"])
        for _ in range(n):
            self.last_losses = self.agent.update(self.replay.sample(batch_size, self.ctx.device))

    def evaluate_if_due(self) -> None:
        self.policy.counts[:] = 0
        row = self.ctx.evaluate_if_due(self.policy)
        if row is not None:
            self.ctx.log_selection(env_steps=row["env_steps"], phase=row["phase"], primitives_eval=int(self.policy.counts.sum()), **histogram(self.policy.counts, "eval"), **histogram(self.train_counts, "train"))
            self.train_counts[:] = 0

    def choose(self, obs: np.ndarray) -> tuple[int, np.ndarray]:
        if self.primitives_done < int(self.cfg["random_primitives"]):
            k = int(torch.randint(0, len(PRIMITIVES), ()))
            params = (torch.rand(self.library.param_dim) * 2 - 1).numpy() * self.masks[k]
            return k, params.astype(np.float32)
        return self.agent.actor.act(torch.as_tensor(obs, dtype=torch.float32, device=self.ctx.device), deterministic=False)

    def episode(self) -> dict[str, Any]:
        ctx, cfg = self.ctx, self.cfg
        obs, _ = self.env.reset()
        gripper, ep_return, success, primitives, done = OPEN, 0.0, False, 0, False
        primitive_steps, cut, gamma = 0, False, float(cfg["gamma"])
        while not done and ctx.online_steps_left > 0:
            k, params = self.choose(obs)
            name = PRIMITIVES[k]
            keypoints = self.view.keypoints().get(name)
            score = affordance_score(self.library.position(name, params), keypoints, self.view.keypoint_box)
            run = self.library.start(name, params, obs, gripper)
            start_obs, reward, reward_sum, reward_discounted, steps, terminated = obs, 0.0, 0.0, 0.0, 0, False
            while ctx.online_steps_left > 0:
                action = run.next_action(obs)
                if action is None:
                    break
                obs, reward, terminated, truncated, info = self.env.step(action)
                reward_discounted += gamma**steps * float(reward)
                steps += 1
                reward_sum += float(reward)
                ep_return += float(reward)
                success |= bool(info["success"])
                if terminated or truncated:
                    done = True
                    break
            gripper = run.gripper
            primitive_steps += steps
            # the budget cut it if, asked once more (no env step), it would still act
            cut |= ctx.online_steps_left == 0 and not done and run.next_action(obs) is not None
            task_reward = {"last": float(reward), "sum": reward_sum, "smdp": reward_discounted}[cfg["primitive_reward"]]
            discount = gamma**steps if cfg["primitive_reward"] == "smdp" else gamma
            shaped = float(cfg["reward_scale"]) * task_reward - float(cfg["affordance_penalty"]) * (1.0 - score)
            self.replay.add(start_obs, k, params, shaped, obs, bool(terminated), discount)
            self.primitives_done += 1
            self.train_counts[k] += 1
            primitives += 1
            if self.primitives_done > int(cfg["random_primitives"]) and self.replay.size >= 1:
                self.update_credit += steps * float(cfg["updates_per_env_step"])
                n = int(self.update_credit)
                self.update_credit -= n
                self.updates(n)
        return {"episode_return": ep_return, "episode_success": float(success), "primitives": primitives, "primitive_steps": primitive_steps, "budget_cut": int(cut)}

    # -- the run -------------------------------------------------------------------------
    def train(self, saved: dict[str, Any] | None) -> None:
        ctx, cfg = self.ctx, self.cfg
        if saved is None:
            added = 0
            if cfg["offline_logs"] == "atomic":
                added = add_offline_logs(self.replay, ctx, self.view, self.library.param_dim, float(cfg["reward_scale"]), float(cfg["gamma"]))
            ctx.log(f"replay: {added} offline transitions as atomic primitives (offline_logs={cfg['offline_logs']}); parameter dims {self.library.dims}")
        chunk = max(1, int(cfg["offline_log_every"]))
        while ctx.offline_step < ctx.budget.offline_steps:
            steps = min(chunk, ctx.budget.offline_steps - ctx.offline_step)
            if self.replay.size > 0:
                self.updates(steps)
            ctx.report_offline(ctx.offline_step + steps)
            ctx.log_train(phase="offline", updates=self.agent.updates, **self.last_losses, episode_return=math.nan, episode_success=math.nan, primitives=0, primitive_steps=0, budget_cut=0)
            if ctx.checkpoint_due():
                self.save("offline")
        if ctx.evals_done == 0:
            self.evaluate_if_due()
            self.save("online")
        while ctx.online_steps_left > 0:
            row = self.episode()
            ctx.log_train(phase="online", updates=self.agent.updates, **self.last_losses, **row)
            self.evaluate_if_due()
            if ctx.checkpoint_due():
                self.save("online")
        self.evaluate_if_due()
        self.save("done")
        self.env.close()


def train_maple(ctx: TrainContext) -> None:
    saved = ctx.load_checkpoint()
    rng = capture_rng_state()  # building the networks draws weights: a resumed run restores its RNGs after
    run = MapleRun(ctx)
    if saved is not None:
        run.restore(saved)
        restore_rng_state(rng)
    run.train(saved)
