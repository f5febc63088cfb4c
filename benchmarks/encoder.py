"""`harness bench encoder`: cost of the DT with state vs image observations.

Times one DT update (forward, Gaussian NLL, backward, AdamW step) and one policy forward pass
(a batch of one window, as when acting) at the DT's `quick` sizes, on random inputs shaped
like ManiSkill PickCube's observations: state (42 numbers) and rgbd (29 proprioception +
a 4x128x128 image, through the CNN of methods/obs_encoder.py), on `--device` (auto: CUDA
where available; on CUDA each timing waits for the GPU to finish, `torch.cuda.synchronize`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import torch

from harness.method_config import resolve_config
from harness.registry import register_benchmark
from methods.dt.model import DecisionTransformer, DTShape, gaussian_log_prob

MODES = {"state": (42, None), "rgbd": (29 + 4 * 128 * 128, (4, 128, 128))}


def _best_seconds(fn: Callable[[], Any], repeats: int, device: str = "cpu") -> float:
    sync = torch.cuda.synchronize if device == "cuda" else (lambda: None)
    fn()  # warm-up
    sync()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        sync()
        best = min(best, time.perf_counter() - start)
    return best


def _time_mode(mode: str, cfg: dict[str, Any], repeats: int, act_dim: int, device: str = "cpu") -> dict[str, Any]:
    """One row: update and act time of the DT at `cfg`'s sizes for observation mode `mode`."""
    obs_dim, image_shape = MODES[mode]
    batch, context = int(cfg["batch_size"]), int(cfg["H"])
    shape = DTShape(obs_dim=obs_dim, act_dim=act_dim, context=context, max_timestep=101, embed_dim=int(cfg["embed_dim"]), n_layers=int(cfg["n_layers"]), n_heads=int(cfg["n_heads"]), image_shape=image_shape)
    model = DecisionTransformer(shape).to(device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=1e-4)
    states, actions = torch.rand(batch, context, obs_dim, device=device), torch.rand(batch, context, act_dim, device=device) * 2 - 1
    rtg, steps = torch.zeros(batch, context, 1, device=device), torch.arange(context, device=device).repeat(batch, 1)

    def update() -> None:
        out = model(rtg, states, actions, steps)
        loss = -gaussian_log_prob(actions, out.mu, out.log_std).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    @torch.no_grad()
    def act() -> None:
        model(rtg[:1], states[:1], actions[:1], steps[:1])

    return {
        "mode": mode,
        "obs_dim": obs_dim,
        "batch": batch,
        "H": context,
        "update_ms": 1000 * _best_seconds(update, repeats, device),
        "act_ms": 1000 * _best_seconds(act, repeats, device),
        "params": sum(p.numel() for p in model.parameters()),
        "threads": torch.get_num_threads(),
        "device": device,
    }


def bench_encoder(budget: str = "quick", repeats: int = 5, threads: int = 1, act_dim: int = 7, device: str = "auto") -> list[dict[str, Any]]:
    from harness.runner import resolve_device

    device = resolve_device(device)
    cfg = resolve_config("dt", None, budget, ())
    torch.set_num_threads(int(threads))
    torch.manual_seed(0)
    return [_time_mode(mode, cfg, repeats, act_dim, device) for mode in MODES]


@register_benchmark("encoder")
def run(console_print: Callable[..., Any] = print, device: str = "auto", **kwargs: Any) -> list[dict[str, Any]]:
    """`harness bench encoder [--device auto|cpu|cuda] [--set budget=quick --set threads=1 --set repeats=5]`."""
    rows = bench_encoder(device=device, **kwargs)
    state_ms = rows[0]["update_ms"]
    console_print(f"DT cost per update / act on {rows[0]['device']}, {rows[0]['threads']} thread(s), '{kwargs.get('budget', 'quick')}' sizes, best of {kwargs.get('repeats', 5)}")
    console_print(f"{'mode':>6} {'obs dim':>8} {'B x H':>8} {'update ms':>10} {'x state':>8} {'act ms':>8} {'params':>9}")
    for r in rows:
        console_print(f"{r['mode']:>6} {r['obs_dim']:>8} {str(r['batch']) + 'x' + str(r['H']):>8} {r['update_ms']:>10.1f} {r['update_ms'] / state_ms:>8.1f} {r['act_ms']:>8.1f} {r['params']:>9}")
    return rows
