"""Checks of a resolved `her` / `sac` config, run before any file is written (no SB3 import)."""

from __future__ import annotations

from typing import Any

from harness.errors import UserError
from harness.method_config import is_number

GOAL_STRATEGIES = ("future", "final", "episode")


def check_sb3_config(method: str, config: dict[str, Any], goal_conditioned: bool) -> None:
    arch = config.get("net_arch")
    if not isinstance(arch, list) or not arch or not all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in arch):
        raise UserError(f"{method}: net_arch must be a non-empty list of positive ints, got {arch!r}")
    for key in ("batch_size", "train_freq", "offline_log_every"):
        if int(config[key]) < 1:
            raise UserError(f"{method}: {key} must be >= 1, got {config[key]!r}")
    learning_rate = config.get("learning_rate")
    if not is_number(learning_rate) or learning_rate <= 0:
        raise UserError(f"{method}: learning_rate must be a finite number > 0, got {learning_rate!r}")
    for key in ("learning_starts", "gradient_steps"):
        if int(config[key]) < 0:
            raise UserError(f"{method}: {key} must be >= 0, got {config[key]!r}")
    if config.get("buffer_size") is not None and int(config["buffer_size"]) < 1:
        raise UserError(f"{method}: buffer_size must be >= 1 or null (null: every offline and online transition), got {config['buffer_size']!r}")
    if not 0.0 < float(config["gamma"]) <= 1.0 or not 0.0 < float(config["tau"]) <= 1.0:
        raise UserError(f"{method}: gamma and tau must be in (0, 1], got gamma={config['gamma']!r}, tau={config['tau']!r}")
    ent = config["ent_coef"]
    if isinstance(ent, str):
        if not (ent == "auto" or ent.startswith("auto_")):
            raise UserError(f"{method}: ent_coef must be a number, 'auto' or 'auto_<initial value>', got {ent!r}")
    elif not isinstance(ent, (int, float)) or isinstance(ent, bool) or ent < 0:
        raise UserError(f"{method}: ent_coef must be a number >= 0, 'auto' or 'auto_<initial value>', got {ent!r}")
    if goal_conditioned:
        if str(config["goal_selection_strategy"]) not in GOAL_STRATEGIES:
            raise UserError(f"{method}: unknown goal_selection_strategy {config['goal_selection_strategy']!r} (valid: {', '.join(GOAL_STRATEGIES)})")
        if int(config["n_sampled_goal"]) < 1:
            raise UserError(f"{method}: n_sampled_goal must be >= 1, got {config['n_sampled_goal']!r}")
