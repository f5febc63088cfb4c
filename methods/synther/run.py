"""One `synther` run: SAC (methods/her/sb3_run.py) whose batches are half real, half synthetic.

    1. the shared offline logs go into the real replay buffer (as for `sac`);
    2. a diffusion model (diffusion.py) is trained on them and fills the synthetic store with
       `synthetic_size` transitions; the budget's offline gradient steps follow on 50/50 batches;
    3. online: every `retrain_every` env steps a freshly initialised diffusion model is trained on
       the whole real replay and the synthetic store is refilled (the retrain at env step k runs
       in step k's callback, before SB3 stores step k: logs + the first k - 1 online transitions);
       SAC takes `gradient_steps` (the update-to-data ratio) updates per env step on 50/50 batches.

Synthetic transitions are never env steps: the budget, the evaluation and the checkpoints are
the harness's, through train_sb3. Each retrain writes one train.csv row (phase `retrain`) with
its fidelity (fidelity.py) and its cost (diffusion_s: training, sample_s: generation).
Checkpoints hold the synthetic store (with the replay buffer's state) and the last diffusion
model with its EMA (`sb3_diffusion-*.pt`), all as data (loaded with weights_only=True).
"""

from __future__ import annotations

import io
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.errors import UserError
from harness.method_api import TrainContext
from harness.records.checkpoint_file import load_checkpoint_file
from methods.her.sb3_run import SB3Extension, train_sb3
from methods.synther.diffusion import DiffusionSettings, TransitionDiffusion
from methods.synther.fidelity import fidelity
from methods.synther.mixed_buffer import MixedReplayBuffer


class SynthERExtension(SB3Extension):
    def __init__(self, ctx: TrainContext) -> None:
        self.ctx, self.cfg = ctx, ctx.config
        self.settings = DiffusionSettings.from_config(self.cfg)
        self.diffusion: TransitionDiffusion | None = None

    def sac_kwargs(self, kwargs: dict[str, Any]) -> dict[str, Any]:
        return kwargs | {"replay_buffer_class": MixedReplayBuffer, "replay_buffer_kwargs": {"real_ratio": float(self.cfg["real_ratio"])}}

    def after_logs_loaded(self, model: Any) -> None:
        self.refill(model)

    def on_env_step(self, model: Any) -> None:
        ctx, every = self.ctx, int(self.cfg["retrain_every"])
        if ctx.env_steps % every == 0 and ctx.online_steps_left > 0:
            self.refill(model)

    def refill(self, model: Any) -> None:
        """Train a fresh diffusion model on every real transition; replace the synthetic store."""
        ctx, buffer = self.ctx, model.replay_buffer
        real = buffer.real_transitions()
        x = real.flat()
        self.diffusion = TransitionDiffusion(x.shape[1], self.settings, ctx.device)
        diffusion_s = self.diffusion.fit(x)
        started = time.monotonic()
        synthetic = self.diffusion.sample(int(self.cfg["synthetic_size"]), ctx.task_info.obs_dim, ctx.task_info.act_dim)
        sample_s = time.monotonic() - started
        buffer.set_synthetic(synthetic)
        checks = fidelity(synthetic.flat(), x, ctx.task_info.obs_dim, ctx.task_info.act_dim, np.random.default_rng([ctx.spec.seed, ctx.env_steps]), int(self.cfg["fidelity_queries"]))
        ctx.log_train(phase="retrain", updates=int(model._n_updates), actor_loss=math.nan, critic_loss=math.nan, ent_coef=math.nan, episode_return=math.nan, episode_success=math.nan, q_start=math.nan, discounted_return=math.nan,
                      real_transitions=len(real), synthetic=len(synthetic), diffusion_loss=round(self.diffusion.final_loss, 6), **{k: round(v, 6) for k, v in checks.items()},
                      diffusion_s=round(diffusion_s, 3), sample_s=round(sample_s, 3))
        ctx.log(f"synther retrain on {len(real)} real transitions: {len(synthetic)} synthetic, w1 {checks['w1']:.3f}, dyn_err {checks['dyn_err']:.3f} (real {checks['dyn_err_real']:.3f}), {diffusion_s:.1f}s train + {sample_s:.1f}s sampling")

    def checkpoint_files(self, tag: str) -> dict[str, bytes]:
        if self.diffusion is None:
            return {}
        data = io.BytesIO()
        torch.save(self.diffusion.state_dict(), data)
        return {f"sb3_diffusion-{tag}.pt": data.getvalue()}

    def restore(self, files: list[Path]) -> None:
        for path in files:
            if not path.exists():
                raise RuntimeError(f"checkpoint names {path.name} that is not in {path.parent}")
            state = load_checkpoint_file(path, map_location=self.ctx.device)  # data only: a file naming code is refused
            self.diffusion = TransitionDiffusion(state["net"]["proj.weight"].shape[1], self.settings, self.ctx.device)
            self.diffusion.load_state_dict(state)


def train_synther(ctx: TrainContext) -> None:
    if ctx.task_info.image_shape is not None:
        raise UserError(f"synther: task {ctx.task_info.name!r} has image observations; SynthER models flat state transitions (use a state task)")
    train_sb3(ctx, goal_conditioned=False, extension=SynthERExtension(ctx))
