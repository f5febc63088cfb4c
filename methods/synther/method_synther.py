"""SynthER (Lu, Ball, Teh, Parker-Holder, NeurIPS 2023): SAC on replay upsampled by a diffusion model."""

from __future__ import annotations

from typing import Any

from harness.method_api import Method, TrainContext
from harness.registry import register_method
from methods.synther.settings import check_synther_config


@register_method("synther")
class SynthER(Method):
    @classmethod
    def check_config(cls, config: dict[str, Any]) -> None:
        check_synther_config(config)

    def train(self, ctx: TrainContext) -> None:
        from methods.synther.run import train_synther

        train_synther(ctx)
