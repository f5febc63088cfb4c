"""One `her` / `sac` run: stable-baselines3's SAC driven through the harness protocol.

    1. the shared offline logs go into SB3's replay buffer, episode by episode (`add` per
       transition, the last one `done` with `TimeLimit.truncated`, so HerReplayBuffer knows the
       episode boundaries and SAC bootstraps through them);
    2. `budget.offline_steps` gradient steps on them (`model.train`, in chunks);
    3. the evaluation at env step 0, by the harness's evaluator;
    4. `model.learn` on `ctx.make_env()` (for HER through `ctx.goal_env`), stopped by a
       callback exactly at the budget; evaluations at episode ends when due.

Checkpoints (between episodes only, i.e. when the last collected step ended an episode and its
gradient step is done): SB3's model and replay buffer, as plain data (sb3_state.py: no pickled
code, loaded with weights_only=True), are written atomically to versioned files in
`checkpoints/`, then `ctx.save_checkpoint` records their names; files of older checkpoints
than the backup are deleted. A resumed run re-resets the episode that had just started with the
same reset seed, so it continues exactly as the uninterrupted run would.

A SAC variant adds its own parts through an `SB3Extension` (SynthER: methods/synther/run.py):
extra SAC arguments, a step after the logs are loaded, a step after each online env step, and
files of its own in each checkpoint.

Each online episode's train.csv row also holds `q_start`, the critics' value of its first state
under the deterministic action, min(Q1, Q2)(s0, μ(s0)) as SAC's target takes it, and
`discounted_return`, Σ γ^t r_t of the rewards SAC trains on (HER: the goal reward), over the
episode as run. Q estimates the untruncated return (SAC bootstraps through the time limit), so
q_start may exceed discounted_return by up to γ^T times the value at the horizon; far more than
that is the critics' overestimation (reports/credibility/PLAN.md, S2). Neither touches an RNG, so
the runs are the same as without them.

Logged offline episodes lack the observation after their last action (`Trajectory` stores only
the observations before each action), so each contributes its first T - 1 transitions.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from harness.errors import UserError
from harness.method_api import TRAIN_RESET_SEED_BASE, TrainContext
from harness.protocol.rng_state import capture_rng_state, restore_rng_state
from harness.protocol.vector_evaluation import StatelessEpisodes
from harness.records.atomic_files import write_bytes_atomic
from harness.records.checkpoint_file import DamagedCheckpoint, checkpoint_bytes, load_checkpoint_file
from methods.her.sb3_state import buffer_state, model_state, restore_buffer_state, restore_model_state

TRAIN_COLUMNS = ("phase", "updates", "actor_loss", "critic_loss", "ent_coef", "episode_return", "episode_success", "q_start", "discounted_return")
LOSS_KEYS = {"actor_loss": "train/actor_loss", "critic_loss": "train/critic_loss", "ent_coef": "train/ent_coef"}


class SB3Extension:
    """What a SAC variant adds to `train_sb3`; the base class adds nothing."""

    def sac_kwargs(self, kwargs: dict[str, Any]) -> dict[str, Any]:
        return kwargs

    def after_logs_loaded(self, model: Any) -> None:
        """Fresh runs only: the offline logs are in the replay buffer, no gradient step taken yet."""

    def on_env_step(self, model: Any) -> None:
        """After each online env step, inside SB3's `on_step` callback: before SB3 stores that
        step's transition and before its gradient steps."""

    def checkpoint_files(self, tag: str) -> dict[str, bytes]:
        """Extra files for the checkpoint `tag`: name (starting with `sb3_`) -> contents."""
        return {}

    def restore(self, files: list[Path]) -> None:
        """A resumed run: the files `checkpoint_files` wrote for the checkpoint being resumed."""


class SB3Policy:
    """The evaluator's deterministic policy: SB3 `predict(obs, deterministic=True)`, with the goal
    view's flat -> dict conversion for goal-conditioned models."""

    def __init__(self, model: Any, to_model_obs: Any = None) -> None:
        self.model = model
        self.to_model_obs = to_model_obs

    def reset(self) -> None:
        pass

    def start_episodes(self, n: int) -> StatelessEpisodes:
        """The batched evaluator's hook: stateless, so each episode acts through act()."""
        return StatelessEpisodes(self)

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = self.to_model_obs(obs) if self.to_model_obs is not None else obs
        action, _ = self.model.predict(x, deterministic=True)
        return np.asarray(action, dtype=np.float32).reshape(-1)


def buffer_size(cfg: dict[str, Any], ctx: TrainContext) -> int:
    """`buffer_size: null` sizes the buffer to hold every offline and online transition."""
    if cfg.get("buffer_size") is not None:
        return int(cfg["buffer_size"])
    return int(ctx.dataset.transitions + ctx.budget.online_steps + 1)


def sac_kwargs(cfg: dict[str, Any], ctx: TrainContext, goal_conditioned: bool) -> dict[str, Any]:
    from stable_baselines3 import HerReplayBuffer

    kwargs: dict[str, Any] = {
        "learning_rate": float(cfg["learning_rate"]),
        "buffer_size": buffer_size(cfg, ctx),
        "learning_starts": int(cfg["learning_starts"]),
        "batch_size": int(cfg["batch_size"]),
        "tau": float(cfg["tau"]),
        "gamma": float(cfg["gamma"]),
        "train_freq": int(cfg["train_freq"]),
        "gradient_steps": int(cfg["gradient_steps"]),
        "ent_coef": cfg["ent_coef"],
        "policy_kwargs": {"net_arch": [int(n) for n in cfg["net_arch"]]},
        "device": ctx.device,
        "verbose": 0,
    }
    image_shape = ctx.task_info.image_shape
    if image_shape is not None and not goal_conditioned:
        from methods.her.image_features import ImageFeatures

        kwargs["policy_kwargs"] |= {"features_extractor_class": ImageFeatures, "features_extractor_kwargs": {"image_shape": tuple(image_shape)}}
    if goal_conditioned:
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": int(cfg["n_sampled_goal"]), "goal_selection_strategy": str(cfg["goal_selection_strategy"])}
    return kwargs


def load_offline_logs(model: Any, ctx: TrainContext, goal_env: Any | None) -> int:
    """Add the shared logs to the model's replay buffer as complete episodes; returns transitions added.

    HER: dict observations from the goal view's conversion, rewards the sparse goal reward of the
    next observation (what the goal view's `step` returns). SAC: flat observations, logged
    shaped rewards."""
    buffer = model.replay_buffer
    added = 0
    for traj in ctx.dataset.trajectories:
        steps = len(traj) - 1
        if steps < 1:
            continue
        if goal_env is not None:
            goal_obs = goal_env.goal_obs(traj.observations)
            rewards = goal_env.compute_reward(goal_obs["achieved_goal"][1:], goal_obs["desired_goal"][1:], None)
        else:
            rewards = traj.rewards[:steps]
        for t in range(steps):
            last = t == steps - 1
            if goal_env is not None:
                obs = {k: v[t][None] for k, v in goal_obs.items()}
                next_obs = {k: v[t + 1][None] for k, v in goal_obs.items()}
            else:
                obs, next_obs = traj.observations[t][None], traj.observations[t + 1][None]
            buffer.add(obs, next_obs, traj.actions[t][None], np.array([rewards[t]], np.float32), np.array([last]), [{"TimeLimit.truncated": last}])
            added += 1
    return added


def start_value(model: Any, obs: Any) -> float:
    """min over the critics of Q(s, μ(s)) at the (vectorised, one env) observation `obs`."""
    import torch

    with torch.no_grad():
        tensor, _ = model.policy.obs_to_tensor(obs)
        action = model.policy.actor(tensor, deterministic=True)
        return float(torch.min(torch.cat(model.policy.critic(tensor, action), dim=1)).item())


def last_losses(model: Any) -> dict[str, float]:
    values = model.logger.name_to_value
    return {name: float(values[key]) if key in values else math.nan for name, key in LOSS_KEYS.items()}


class Checkpointer:
    """SB3 files first (atomic, versioned), then the harness checkpoint naming them."""

    def __init__(self, ctx: TrainContext, model: Any, kept: list[list[str]], extension: SB3Extension | None = None) -> None:
        self.ctx, self.model = ctx, model
        self.extension = extension or SB3Extension()
        self.kept = kept  # file names of the last two checkpoints (current, backup)

    def save(self, phase: str) -> None:
        ctx = self.ctx
        folder = ctx.folder.checkpoint_dir
        folder.mkdir(parents=True, exist_ok=True)
        tag = f"{ctx.offline_step}-{ctx.env_steps}-{ctx.train_episodes}"
        names = [f"sb3_model-{tag}.pt", f"sb3_replay-{tag}.pt"]
        write_bytes_atomic(folder / names[0], checkpoint_bytes(model_state(self.model)))
        write_bytes_atomic(folder / names[1], checkpoint_bytes(buffer_state(self.model.replay_buffer)))
        extra = self.extension.checkpoint_files(tag)
        for name, data in extra.items():
            write_bytes_atomic(folder / name, data)
        names += list(extra)
        ctx.save_checkpoint({"phase": phase, "sb3_model": names[0], "sb3_replay": names[1], "extra": list(extra), "kept": [names] + self.kept[:1]})
        self.kept = [names] + self.kept[:1]
        keep = {n for group in self.kept for n in group}
        for path in folder.glob("sb3_*"):
            if path.name not in keep:
                path.unlink(missing_ok=True)


def load_sb3_file(path: Path, device: str) -> dict[str, Any]:
    try:
        return load_checkpoint_file(path, map_location=device)  # data only: a file naming code is refused
    except DamagedCheckpoint:
        raise RuntimeError(f"checkpoint file {path} is damaged") from None


def make_callback(ctx: TrainContext, policy: SB3Policy, checkpointer: Checkpointer, extension: SB3Extension) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class HarnessCallback(BaseCallback):
        """Evaluations at episode ends, checkpoints between episodes, a stop exactly at the budget."""

        def __init__(self) -> None:
            super().__init__()
            self.last_step_done = False
            self._new_episode()

        def _new_episode(self) -> None:
            self.episode_return, self.episode_success = 0.0, False
            self.episode_step, self.q_start, self.discounted_return = 0, math.nan, 0.0

        def _on_rollout_start(self) -> None:
            # the previous rollout's transitions are stored and its gradient steps done
            if self.last_step_done and ctx.checkpoint_due():
                checkpointer.save("online")
            self.last_step_done = False

        def _on_step(self) -> bool:
            extension.on_env_step(self.model)
            info = self.locals["infos"][0]
            done = bool(self.locals["dones"][0])
            if self.episode_step == 0:  # the model's last observation is still this step's, the episode's first
                self.q_start = start_value(self.model, self.model._last_obs)
            self.discounted_return += self.model.gamma**self.episode_step * float(self.locals["rewards"][0])
            self.episode_step += 1
            self.episode_return += float(info.get("shaped_reward", self.locals["rewards"][0]))
            self.episode_success |= bool(info["success"])
            if done or ctx.online_steps_left == 0:
                ctx.log_train(phase="online", updates=int(self.model._n_updates), **last_losses(self.model), episode_return=self.episode_return, episode_success=float(self.episode_success), q_start=self.q_start, discounted_return=self.discounted_return)
                self._new_episode()
                ctx.evaluate_if_due(policy)
            self.last_step_done = done
            return ctx.online_steps_left > 0

    return HarnessCallback()


def train_sb3(ctx: TrainContext, goal_conditioned: bool, extension: SB3Extension | None = None) -> None:
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    cfg = ctx.config
    extension = extension or SB3Extension()
    saved = ctx.load_checkpoint()
    rng = capture_rng_state()  # building the model draws initial weights: restore the run's RNGs after

    flat_env = ctx.make_env()
    env = ctx.goal_env(flat_env) if goal_conditioned else flat_env
    vec_env = DummyVecEnv([lambda: Monitor(env)])
    folder = ctx.folder.checkpoint_dir
    model = SAC("MultiInputPolicy" if goal_conditioned else "MlpPolicy", vec_env, **extension.sac_kwargs(sac_kwargs(cfg, ctx, goal_conditioned)))
    if saved is None:
        model.action_space.seed(ctx.spec.seed)
        added = load_offline_logs(model, ctx, env if goal_conditioned else None)
        ctx.log(f"replay buffer: {added} offline transitions from {len(ctx.dataset.trajectories)} logged episodes (capacity {model.buffer_size})")
        extension.after_logs_loaded(model)
        kept: list[list[str]] = []
    else:
        pickled = [n for n in (saved["sb3_model"], saved["sb3_replay"]) if not n.endswith(".pt")]
        if pickled:
            raise UserError(f"checkpoint {folder / 'last.pt'} names SB3 files in SB3's pickle format ({', '.join(pickled)}, written before checkpoints became data only): records never run code, so the run does not resume from them; move {folder} away to start the run over")
        missing = [n for n in (saved["sb3_model"], saved["sb3_replay"]) if not (folder / n).exists()]
        if missing:
            raise RuntimeError(f"checkpoint names SB3 file(s) {missing} that are not in {folder}")
        restore_model_state(model, load_sb3_file(folder / saved["sb3_model"], ctx.device))
        restore_buffer_state(model.replay_buffer, load_sb3_file(folder / saved["sb3_replay"], "cpu"))
        kept = saved["kept"]
        extension.restore([folder / n for n in saved.get("extra", [])])
        restore_rng_state(rng)
    model.set_logger(configure(str(Path(ctx.folder.path) / "tensorboard"), ["tensorboard"]))
    policy = SB3Policy(model, env.goal_obs if goal_conditioned else None)
    checkpointer = Checkpointer(ctx, model, kept, extension)

    # offline gradient steps on the logs
    chunk = max(1, int(cfg["offline_log_every"]))
    while ctx.offline_step < ctx.budget.offline_steps:
        steps = min(chunk, ctx.budget.offline_steps - ctx.offline_step)
        model.train(gradient_steps=steps, batch_size=model.batch_size)
        ctx.report_offline(ctx.offline_step + steps)
        ctx.log_train(phase="offline", updates=int(model._n_updates), **last_losses(model), episode_return=math.nan, episode_success=math.nan, q_start=math.nan, discounted_return=math.nan)
        model.logger.dump(step=ctx.offline_step)
        if ctx.checkpoint_due():
            checkpointer.save("offline")
    if ctx.evals_done == 0:
        ctx.evaluate_if_due(policy)
        checkpointer.save("online")

    # online: exactly the budget's env steps
    if ctx.online_steps_left > 0:
        first = ctx.env_steps == 0 and ctx.train_episodes == 0
        if not first:
            # re-reset the episode that had just begun when the checkpoint was taken, same seed
            vec_env.seed(TRAIN_RESET_SEED_BASE * (ctx.spec.seed + 1) + ctx.train_episodes - 1)
            model._last_obs = vec_env.reset()
            model._last_episode_starts = np.ones((1,), dtype=bool)
        model.learn(total_timesteps=ctx.online_steps_left, callback=make_callback(ctx, policy, checkpointer, extension), reset_num_timesteps=first, tb_log_name="online")
    ctx.evaluate_if_due(policy)
    checkpointer.save("done")
    vec_env.close()
