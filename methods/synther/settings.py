"""Checks of a resolved `synther` config, run before any file is written (no SB3 or torch import)."""

from __future__ import annotations

from typing import Any

from harness.errors import UserError
from methods.her.settings import check_sb3_config

POSITIVE_INTS = ("retrain_every", "synthetic_size", "diffusion_width", "diffusion_blocks", "diffusion_batch_size", "ema_update_every", "sample_steps", "sample_batch", "fidelity_queries")


def check_synther_config(config: dict[str, Any]) -> None:
    check_sb3_config("synther", config, goal_conditioned=False)
    for key in POSITIVE_INTS:
        value = config.get(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise UserError(f"synther: {key} must be an int >= 1, got {value!r}")
    if not isinstance(config.get("diffusion_steps"), int) or config["diffusion_steps"] < 0:
        raise UserError(f"synther: diffusion_steps must be an int >= 0, got {config.get('diffusion_steps')!r}")
    if not 0.0 < float(config["real_ratio"]) <= 1.0:
        raise UserError(f"synther: real_ratio must be in (0, 1], got {config['real_ratio']!r}")
    if not 0.0 <= float(config["ema_beta"]) < 1.0:
        raise UserError(f"synther: ema_beta must be in [0, 1), got {config['ema_beta']!r}")
    for key in ("diffusion_learning_rate", "diffusion_weight_decay"):
        if float(config[key]) < 0 or (key == "diffusion_learning_rate" and float(config[key]) == 0):
            raise UserError(f"synther: {key} must be {'> 0' if key == 'diffusion_learning_rate' else '>= 0'}, got {config[key]!r}")
