"""Registers `maple` and checks its resolved config before any file is written."""

from __future__ import annotations

from typing import Any

from harness.errors import UserError
from harness.method_api import Method, TrainContext
from harness.method_config import is_number
from harness.registry import register_method

OFFLINE_LOGS = ("atomic", "none")
PRIMITIVE_REWARDS = ("last", "sum", "smdp")


def check_maple_config(config: dict[str, Any]) -> None:
    hidden = config.get("hidden")
    if not isinstance(hidden, list) or not hidden or not all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in hidden):
        raise UserError(f"maple: hidden must be a non-empty list of positive ints, got {hidden!r}")
    for key in ("batch_size", "offline_log_every"):
        if not isinstance(config[key], int) or config[key] < 1:
            raise UserError(f"maple: {key} must be an int >= 1, got {config[key]!r}")
    if not isinstance(config["random_primitives"], int) or config["random_primitives"] < 0:
        raise UserError(f"maple: random_primitives must be an int >= 0, got {config['random_primitives']!r}")
    for key in ("learning_rate", "init_alpha"):
        if not is_number(config[key]) or config[key] <= 0:
            raise UserError(f"maple: {key} must be a finite number > 0, got {config[key]!r}")
    for key in ("affordance_penalty", "updates_per_env_step", "reward_scale", "task_entropy_scale"):
        if not is_number(config[key]) or config[key] < 0:
            raise UserError(f"maple: {key} must be a finite number >= 0, got {config[key]!r}")
    for key in ("gamma", "tau"):
        if not is_number(config[key]) or not 0.0 < float(config[key]) <= 1.0:
            raise UserError(f"maple: {key} must be in (0, 1], got {config[key]!r}")
    if config["offline_logs"] not in OFFLINE_LOGS:
        raise UserError(f"maple: unknown offline_logs {config['offline_logs']!r} (valid: {', '.join(OFFLINE_LOGS)})")
    if config["primitive_reward"] not in PRIMITIVE_REWARDS:
        raise UserError(f"maple: unknown primitive_reward {config['primitive_reward']!r} (valid: {', '.join(PRIMITIVE_REWARDS)})")


@register_method("maple")
class Maple(Method):
    required_task_views = ("primitive_view",)

    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        check_maple_config(config)

    def train(self, ctx: TrainContext) -> None:
        from methods.maple.training import train_maple

        train_maple(ctx)
