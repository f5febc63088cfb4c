"""The training loop shared by every DT-family method: offline pretraining on the shared logs,
then online finetuning with rollouts appended to the replay buffer; the methods differ only in
the experience sampler, bound to each method name in methods/dt/sampling/method_table.py (this
module imports no sampler: the table hands it the classes)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from harness.dataset import OfflineDataset, Trajectory
from harness.errors import UserError
from harness.method_api import Method, TrainContext
from harness.method_config import is_number, require, require_int, require_number
from harness.run_profile import section
from methods.dt.acting import play_episode
from methods.dt.action_loss import ACTION_LOSSES
from methods.dt.batch import SampledBatch, seed_sequence
from methods.dt.exploration import RolloutExploration, check_exploration_config
from methods.dt.heldout_probe import PreSuccessProbe, heldout_indices
from methods.dt.learner import DTLearner, UpdateStats, shape_from_config
from methods.dt.policy import DTPolicy, target_return
from methods.dt.replay import ReplayBuffer
from methods.dt.weight_average import WeightAverage
from methods.obs_encoder import image_size
from methods.obs_normalizer import ObsNormalizer

TRAIN_COLUMNS = (
    "phase",
    "step",
    "online_updates",
    "updates",
    "loss",
    "nll",
    "nll_per_step",
    "action_mse",
    "heldout_presuccess_mse",
    "entropy",
    "temperature",
    "lr",
    "episode_return",
    "episode_success",
    "episode_length",
    "buffer_trajectories",
    "buffer_windows",
    "online_batch_share",
    "rollout_noisy",
    "g_star",
    "eval_target",
    "rollout_target",
)

LR_DECAYS = ("none", "linear", "cosine")


def online_learning_rate(cfg: dict[str, Any], done: int, planned: int) -> float | None:
    """The learning rate of the online update after `done` of `planned` online updates: `online_lr`
    (or, when it is null, the pretraining `lr`) times the `online_lr_decay` factor (none: 1, linear:
    1 - done/planned, cosine: (1 + cos(π·done/planned))/2, reaching 0 at the planned end).
    None when both are unset: the pretraining schedule simply goes on, as before they existed."""
    base, decay = cfg.get("online_lr"), str(cfg["online_lr_decay"])
    if base is None and decay == "none":
        return None
    frac = min(done / planned, 1.0) if planned > 0 else 1.0
    factor = {"none": 1.0, "linear": 1.0 - frac, "cosine": 0.5 * (1.0 + math.cos(math.pi * frac))}[decay]
    return float(cfg["lr"] if base is None else base) * factor


def check_learner_config(cfg: dict[str, Any]) -> None:
    for key in ("H", "embed_dim", "n_layers", "n_heads", "batch_size", "buffer_capacity", "embed_batch_size", "log_every"):
        require_int(cfg, key, 1)
    require(cfg, "n_heads", cfg["embed_dim"] % cfg["n_heads"] == 0, f"a divisor of embed_dim={cfg['embed_dim']}")
    require_number(cfg, "dropout", 0.0, 1.0, high_open=True)
    for key in ("lr", "rtg_scale", "init_temperature"):
        require_number(cfg, key, 0.0, low_open=True)
    for key in ("weight_decay", "grad_clip", "temperature_lr", "updates_per_env_step"):
        require_number(cfg, key, 0.0)
    require_int(cfg, "warmup_steps", 0)
    for key in ("log_std_min", "log_std_max", "fixed_log_std", "target_entropy_per_dim", "eval_target_mult", "rollout_target_mult"):
        require_number(cfg, key, -math.inf)
    # equal bounds fix σ (the squashed head then outputs exactly that value)
    require(cfg, "log_std_max", cfg["log_std_min"] <= cfg["log_std_max"], f"a number >= log_std_min={cfg['log_std_min']}")
    require(cfg, "action_loss", cfg.get("action_loss") in ACTION_LOSSES, ", ".join(ACTION_LOSSES))
    check_exploration_config(cfg)
    require(cfg, "online_lr", cfg.get("online_lr") is None or (is_number(cfg["online_lr"]) and cfg["online_lr"] > 0), "null (the pretraining schedule goes on) or a finite number > 0")
    require(cfg, "online_lr_decay", cfg.get("online_lr_decay") in LR_DECAYS, ", ".join(LR_DECAYS))
    require_number(cfg, "ema_decay", 0.0, 1.0, high_open=True)
    require_number(cfg, "online_batch_share", 0.0, 1.0, high_open=True)
    require_number(cfg, "beta_nll_exponent", 0.0, 1.0)
    require_int(cfg, "heldout_episodes", 0)
    for key in ("select_during_pretraining", "log_selection_diagnostics"):
        require(cfg, key, isinstance(cfg.get(key), bool), "true, false")


def initial_buffer(dataset: OfflineDataset, capacity: int, H: int, withheld: list[int] | tuple[int, ...] = ()) -> ReplayBuffer:
    """The offline logs but the `withheld` episodes, in dataset order; if they exceed the capacity,
    the `capacity` highest-return episodes (as ODT), still in dataset order."""
    order = [i for i in range(len(dataset.trajectories)) if i not in set(withheld)]
    if len(order) > capacity:
        returns = np.array([dataset.trajectories[i].episode_return for i in order])
        order = sorted(order[j] for j in np.argsort(-returns, kind="stable")[:capacity])
    buffer = ReplayBuffer(capacity, H)
    for i in order:
        buffer.add(dataset.trajectories[i], offline_index=i)
    return buffer


def evaluate(ctx: TrainContext, policy: DTPolicy) -> None:
    """The protocol's evaluation; notes in log.txt if the evaluator fed no rewards back."""
    policy.rewards_observed = 0
    if ctx.evaluate_if_due(policy) is not None and policy.rewards_observed == 0:
        ctx.log("note: the evaluator does not call policy.observe(reward); the DT's evaluation return-to-go stayed at the target (see methods/README.md)")


class DTFamilyMethod(Method):
    """A DT learner with the experience sampler `sampler_cls`; both sampler classes are set for each
    registered method by methods/dt/sampling/method_table.py (ExperienceSampler subclasses)."""

    sampler_cls: type  # the method's sampler, online (and offline with select_during_pretraining)
    pretraining_sampler_cls: type  # uniform windows for offline pretraining otherwise

    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        """Called by the runner before any file is written (bad values -> UserError)."""
        check_learner_config(config)
        cls.sampler_cls.check_config(config)

    def train(self, ctx: TrainContext) -> None:
        """Offline pretraining, the evaluation at env step 0, then online episodes until the budget is spent."""
        self.check_config(ctx.config)
        run = DTTraining(ctx, self.sampler_cls, self.pretraining_sampler_cls)
        run.restore()
        run.pretrain_offline()
        evaluate(ctx, run.eval_policy)
        ctx.save_checkpoint(run.state())
        env = ctx.make_env()
        while ctx.online_steps_left > 0:
            run.online_episode(env)


class DTTraining:
    """One DT-family run: learner, replay buffer, samplers, policies and update counters, and the
    steps of its loop (one update, offline pretraining, one online episode)."""

    def __init__(self, ctx: TrainContext, sampler_cls: type, pretraining_sampler_cls: type) -> None:
        cfg = ctx.config
        info = ctx.task_info
        if not ctx.dataset.trajectories:
            raise UserError("the offline logs hold no trajectories: the DT learner needs some to pretrain on")
        self.ctx, self.cfg = ctx, cfg
        normalizer = ObsNormalizer.from_dataset(ctx.dataset, image_size(info.image_shape))
        self.learner = DTLearner(shape_from_config(cfg, info.obs_dim, info.act_dim, info.horizon, info.image_shape), cfg, normalizer, ctx.device)
        withheld = heldout_indices(ctx.dataset, int(cfg["heldout_episodes"]))
        self.probe = PreSuccessProbe(ctx.dataset, withheld, int(cfg["H"]))
        self.buffer = initial_buffer(ctx.dataset, int(cfg["buffer_capacity"]), int(cfg["H"]), withheld)
        n_stages = len(info.stage_names)
        self.sampler = sampler_cls(cfg, ctx.spec.seed, n_stages, ctx.log_selection)
        self.pretrain_sampler = self.sampler if cfg["select_during_pretraining"] else pretraining_sampler_cls(cfg, ctx.spec.seed, n_stages, stream="pretraining")
        # the returns the policies condition on, capped at the largest return the task can attain
        self.g_star = max(t.episode_return for t in ctx.dataset.trajectories)
        self.eval_target = target_return(self.g_star, float(cfg["eval_target_mult"]), info.max_return)
        self.rollout_target = target_return(self.g_star, float(cfg["rollout_target_mult"]), info.max_return)
        ctx.log(f"returns: G* (best offline episode) {self.g_star:.3f}, evaluation target {self.eval_target:.3f}, rollout target {self.rollout_target:.3f}, task's max return {info.max_return}")
        self.ema = WeightAverage(self.learner.model, float(cfg["ema_decay"])) if float(cfg["ema_decay"]) > 0 else None
        self.eval_policy = DTPolicy(self.learner, self.eval_target, info.horizon, model=None if self.ema is None else self.ema.model)
        self.exploration = RolloutExploration(cfg, info.act_dim, seed_sequence(ctx.spec.seed, "exploration"))
        self.rollout_policy = DTPolicy(self.learner, self.rollout_target, info.horizon, exploration=self.exploration)
        self.batch_size = int(cfg["batch_size"])
        self.online_share_rng = seed_sequence(ctx.spec.seed, "online_batch_share")
        self.planned_online_updates = round(ctx.budget.online_steps * float(cfg["updates_per_env_step"]))
        self.sampler.set_schedule(self.planned_online_updates)
        self.counters = {"online_updates": 0, "sampler_updates": 0}
        self.online_drawn = [0, 0]  # windows drawn from online episodes / all, over the current episode's updates

    def restore(self) -> None:
        """Continue from the run's last checkpoint, if it has one."""
        saved = self.ctx.load_checkpoint()
        if saved is None:
            return
        self.learner.load_state_dict(saved["learner"])
        # checkpoints from before the online-phase settings lack these three: such a run had no
        # EMA, exploration stream or online share, so they start afresh where it stopped
        if self.ema is not None:
            if saved.get("ema") is None:
                self.ema = WeightAverage(self.learner.model, self.ema.decay)
                self.eval_policy = DTPolicy(self.learner, self.eval_target, self.ctx.task_info.horizon, model=self.ema.model)
            else:
                self.ema.load_state_dict(saved["ema"])
        if "exploration" in saved:
            self.exploration.load_state_dict(saved["exploration"])
        if "online_share_rng" in saved:
            self.online_share_rng.bit_generator.state = saved["online_share_rng"]
        self.buffer = ReplayBuffer.from_state_dict(saved["buffer"], self.ctx.dataset)
        self.sampler.load_state_dict(saved["sampler"])
        if self.pretrain_sampler is not self.sampler:
            self.pretrain_sampler.load_state_dict(saved["pretrain_sampler"])
        self.counters = dict(saved["counters"])

    def state(self) -> dict[str, Any]:
        return {
            "learner": self.learner.state_dict(),
            "buffer": self.buffer.state_dict(),
            "sampler": self.sampler.state_dict(),
            "pretrain_sampler": self.pretrain_sampler.state_dict(),
            "counters": dict(self.counters),
            "ema": None if self.ema is None else self.ema.state_dict(),
            "exploration": self.exploration.state_dict(),
            "online_share_rng": self.online_share_rng.bit_generator.state,
        }

    def train_step(self, chosen: Any) -> UpdateStats:
        """One gradient step on a batch drawn by the sampler `chosen` (online, with
        `online_batch_share` > 0: that share of the batch uniform from the online episodes'
        windows, the rest from the sampler, as RLPD's symmetric sampling)."""
        online = chosen is self.sampler and self.ctx.env_steps > 0
        # the refresh schedule of the sampler counts the updates it has served
        update = self.counters["sampler_updates"] if chosen is self.sampler else self.learner.updates
        extra = self.online_share_ids() if online else np.zeros(0, dtype=np.int64)
        batch = chosen.sample(self.buffer, self.learner, self.batch_size - len(extra), update)
        full = self.with_online_share(batch, extra)
        windows = self.buffer.windows(full.ids)
        lr = online_learning_rate(self.cfg, self.counters["online_updates"], self.planned_online_updates) if online else None
        if lr is not None:
            self.learner.set_learning_rate(lr)
        stats = self.learner.update(self.learner.inputs(windows), full.weights, step_scheduler=lr is None)
        if self.ema is not None:
            self.ema.update(self.learner.model)
        n = len(batch.ids)
        own = (windows, stats) if not len(extra) else (windows.subset(np.arange(n)), dataclasses.replace(stats, window_nll=stats.window_nll[:n]))
        chosen.after_update(self.buffer, self.learner, batch, *own)
        if chosen is self.sampler:
            self.counters["sampler_updates"] += 1
        if online:
            self.online_drawn[0] += int(self.buffer.is_online(full.ids).sum())
            self.online_drawn[1] += len(full.ids)
        return stats

    def online_share_ids(self) -> np.ndarray:
        """⌊online_batch_share·B⌋ window ids uniform from the online episodes (none before the first)."""
        online = self.buffer.online_window_ids
        m = math.floor(float(self.cfg["online_batch_share"]) * self.batch_size + 1e-9)
        if m == 0 or len(online) == 0:
            return np.zeros(0, dtype=np.int64)
        return online[self.online_share_rng.integers(0, len(online), size=m)]

    def with_online_share(self, batch: SampledBatch, extra: np.ndarray) -> SampledBatch:
        """The sampler's batch of B - m windows followed by the m online ones: the sampler's weights
        keep their proportions over its (B - m)/B of the loss weight, each online window gets 1/B."""
        if not len(extra):
            return batch
        b, m = self.batch_size, len(extra)
        weights = np.asarray(batch.weights, dtype=np.float64)
        weights = np.concatenate([weights / weights.sum() * (b - m) / b, np.full(m, 1.0 / b)])
        return SampledBatch(np.concatenate([batch.ids, extra]), weights)

    def train_row(self, phase: str, stats: list[UpdateStats], **episode: Any) -> dict[str, Any]:
        def mean(key: str) -> float:
            return float(np.mean([getattr(s, key) for s in stats])) if stats else float("nan")

        row = {
            "phase": phase,
            "step": self.ctx.offline_step,
            "online_updates": self.counters["online_updates"],
            "updates": self.learner.updates,
            "loss": mean("loss"),
            "nll": mean("nll"),
            "nll_per_step": mean("nll_per_step"),
            "action_mse": mean("action_mse"),
            "heldout_presuccess_mse": self.probe(self.learner),
            "entropy": mean("entropy"),
            "temperature": self.learner.temperature,
            "lr": float(self.learner.optimizer.param_groups[0]["lr"]),
            "episode_return": float("nan"),
            "episode_success": float("nan"),
            "episode_length": float("nan"),
            "buffer_trajectories": self.buffer.n_trajectories,
            "buffer_windows": self.buffer.n_windows,
            "online_batch_share": float("nan"),
            "rollout_noisy": float("nan"),
            "g_star": self.g_star,
            "eval_target": self.eval_target,
            "rollout_target": self.rollout_target,
        }
        row.update(episode)
        return {k: row[k] for k in TRAIN_COLUMNS}

    def pretrain_offline(self) -> None:
        """The budget's offline updates on the shared logs (those a resumed run has not done yet)."""
        ctx, offline_steps = self.ctx, self.ctx.budget.offline_steps
        log_every = max(int(self.cfg["log_every"]), 1)
        recent: list[UpdateStats] = []
        while ctx.offline_step < offline_steps:
            with section("offline_updates"):
                recent.append(self.train_step(self.pretrain_sampler))
            ctx.report_offline(ctx.offline_step + 1)
            if ctx.offline_step % log_every == 0 or ctx.offline_step == offline_steps:
                ctx.log_train(**self.train_row("offline", recent))
                recent = []
                if ctx.checkpoint_due():
                    ctx.save_checkpoint(self.state())

    def rollout(self, env: Any) -> Trajectory:
        """One episode of the rollout policy (exploring as configured), cut short when the env-step budget runs out."""
        return play_episode(env, self.rollout_policy, keep_going=lambda: self.ctx.online_steps_left > 0)

    def online_episode(self, env: Any) -> None:
        """Roll out, append to D, run the episode's share of updates, log, evaluate if due, checkpoint."""
        ctx = self.ctx
        traj = self.rollout(env)
        self.sampler.on_buffer_change(self.buffer, self.buffer.add(traj))
        stats = []
        self.online_drawn = [0, 0]
        for _ in range(round(len(traj) * float(self.cfg["updates_per_env_step"]))):
            with section("online_updates"):
                stats.append(self.train_step(self.sampler))
            self.counters["online_updates"] += 1
        share = self.online_drawn[0] / self.online_drawn[1] if self.online_drawn[1] else float("nan")
        episode = {"episode_return": traj.episode_return, "episode_success": float(traj.success_once), "episode_length": len(traj), "online_batch_share": share, "rollout_noisy": float(self.exploration.noisy)}
        ctx.log_train(**self.train_row("online", stats, **episode))
        evaluate(ctx, self.eval_policy)
        if ctx.checkpoint_due() or ctx.online_steps_left == 0:
            ctx.save_checkpoint(self.state())
