"""An exponential moving average of the DT's weights, the model the evaluation acts with when
`ema_decay` > 0: after every gradient update (offline and online), θ̄ ← d·θ̄ + (1 − d)·θ, buffers
copied. It starts as a copy of the initial weights; with d = 0.999 the initial copy's share after
the `medium` budget's 8,000 offline updates is 0.999^8000 ≈ 3e-4. Saved in every checkpoint, so a
resumed run evaluates the same averaged weights.
"""

from __future__ import annotations

import copy
from typing import Any

import torch

from methods.dt.model import DecisionTransformer


class WeightAverage:
    def __init__(self, model: DecisionTransformer, decay: float) -> None:
        self.decay = float(decay)
        self.model = copy.deepcopy(model).eval()
        for p in self.model.parameters():
            p.requires_grad_(False)

    @torch.no_grad()
    def update(self, model: DecisionTransformer) -> None:
        for mine, theirs in zip(self.model.parameters(), model.parameters(), strict=True):
            mine.lerp_(theirs.detach(), 1.0 - self.decay)
        for mine, theirs in zip(self.model.buffers(), model.buffers(), strict=True):
            mine.copy_(theirs)

    def state_dict(self) -> dict[str, Any]:
        return self.model.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state)
