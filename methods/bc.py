"""Behaviour cloning on the offline logs, then filtered self-imitation on online rollouts.

Successful online episodes join the training set; evaluations follow the protocol. Image
observations (rgbd tasks) go through the CNN of methods/obs_encoder.py first."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch import nn

from harness.dataset import Trajectory
from harness.method_api import Method, TrainContext
from harness.method_config import require, require_int, require_number
from harness.protocol.vector_evaluation import StatelessEpisodes
from harness.registry import register_method
from methods.obs_encoder import ImageObsEncoder, image_size
from methods.obs_normalizer import ObsNormalizer


def mlp(inp: int, out: int, hidden: int, layers: int) -> nn.Sequential:
    dims = [inp] + [hidden] * layers
    blocks: list[nn.Module] = []
    for a, b in zip(dims[:-1], dims[1:], strict=True):
        blocks += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*blocks, nn.Linear(dims[-1], out), nn.Tanh())


class BCPolicy:
    """Deterministic policy for the evaluator (and, with noise, for rollouts)."""

    def __init__(self, net: nn.Module, normalizer: ObsNormalizer, device: str) -> None:
        self.net, self.normalizer, self.device = net, normalizer, device

    def reset(self) -> None:
        pass

    def start_episodes(self, n: int) -> StatelessEpisodes:
        """The batched evaluator's hook: stateless, so each episode acts through act()."""
        return StatelessEpisodes(self)

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(self.normalizer(obs[None]), device=self.device)
        return self.net(x)[0].cpu().numpy()


@register_method("bc")
class BehaviourCloning(Method):
    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        for key in ("hidden", "layers", "batch_size"):
            require_int(config, key, 1)
        require_number(config, "lr", 0.0, low_open=True)
        require_number(config, "explore_std", 0.0)
        require_number(config, "updates_per_env_step", 0.0)
        require(config, "train_on", config.get("train_on") in ("success", "all"), "success, all")

    def train(self, ctx: TrainContext) -> None:
        cfg = ctx.config
        info = ctx.task_info
        device = ctx.device
        normalizer = ObsNormalizer.from_dataset(ctx.dataset, image_size(info.image_shape))
        hidden, layers = int(cfg["hidden"]), int(cfg["layers"])
        if info.image_shape is None:
            net = mlp(info.obs_dim, info.act_dim, hidden, layers).to(device)
        else:  # the CNN encoder takes the place of the first layer
            net = nn.Sequential(ImageObsEncoder(info.obs_dim, info.image_shape, hidden), nn.ReLU(), mlp(hidden, info.act_dim, hidden, layers - 1)).to(device)
        optim = torch.optim.Adam(net.parameters(), lr=float(cfg["lr"]))
        rng = np.random.default_rng(ctx.spec.seed)
        trajectories = list(ctx.dataset.trajectories)
        if cfg["train_on"] == "success" and any(t.success_once for t in trajectories):
            trajectories = [t for t in trajectories if t.success_once]
        online: list[Trajectory] = []

        saved = ctx.load_checkpoint()
        if saved is not None:
            net.load_state_dict(saved["net"])
            optim.load_state_dict(saved["optim"])
            rng.bit_generator.state = saved["rng"]
            online = saved["online"]

        def state() -> dict[str, Any]:
            return {"net": net.state_dict(), "optim": optim.state_dict(), "rng": rng.bit_generator.state, "online": online}

        def data() -> tuple[np.ndarray, np.ndarray]:
            pool = trajectories + online
            return np.concatenate([t.observations for t in pool]), np.concatenate([t.actions for t in pool])

        obs_all, act_all = data()

        def update() -> float:
            idx = rng.integers(0, len(obs_all), size=int(cfg["batch_size"]))
            x = torch.as_tensor(normalizer(obs_all[idx]), device=device)
            y = torch.as_tensor(act_all[idx], device=device)
            loss = ((net(x) - y) ** 2).mean()
            optim.zero_grad()
            loss.backward()
            optim.step()
            return float(loss.detach())

        policy = BCPolicy(net, normalizer, device)
        while ctx.offline_step < ctx.budget.offline_steps:
            loss = update()
            ctx.report_offline(ctx.offline_step + 1)
            if ctx.offline_step % 100 == 0 or ctx.offline_step == ctx.budget.offline_steps:
                ctx.log_train(phase="offline", step=ctx.offline_step, loss=loss)
            if ctx.checkpoint_due():
                ctx.save_checkpoint(state())
        ctx.evaluate_if_due(policy)
        ctx.save_checkpoint(state())

        env = ctx.make_env()
        while ctx.online_steps_left > 0:
            obs, step_info = env.reset()
            record: dict[str, list] = {k: [] for k in ("observations", "actions", "rewards", "stages", "successes")}
            done = False
            while not done and ctx.online_steps_left > 0:
                action = np.clip(policy.act(obs) + rng.normal(0, float(cfg["explore_std"]), info.act_dim), -1, 1).astype(np.float32)
                next_obs, reward, terminated, truncated, step_info = env.step(action)
                for key, value in (("observations", obs), ("actions", action), ("rewards", reward), ("stages", step_info["stage"]), ("successes", step_info["success"])):
                    record[key].append(value)
                obs, done = next_obs, terminated or truncated
            traj = Trajectory(**{k: np.asarray(v) for k, v in record.items()}, quality="online")
            if traj.success_once:
                online.append(traj)
                obs_all, act_all = data()
            losses = [update() for _ in range(round(len(traj) * float(cfg["updates_per_env_step"])))]
            ctx.log_train(phase="online", step=ctx.offline_step, loss=float(np.mean(losses)) if losses else float("nan"), episode_return=traj.episode_return, episode_success=float(traj.success_once))
            ctx.evaluate_if_due(policy)
            if ctx.checkpoint_due() or ctx.online_steps_left == 0:
                ctx.save_checkpoint(state())
