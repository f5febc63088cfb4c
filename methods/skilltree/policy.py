"""Deployed SkillTree policies for the evaluator: a skill chosen every h steps, its decoder acting
closed-loop on every step in between. The chooser is the soft tree (greedy) or the distilled CART."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from methods.obs_normalizer import ObsNormalizer
from methods.skilltree.skill_model import SkillModel
from methods.skilltree.soft_tree import SoftDecisionTree


class SkillPolicy:
    def __init__(self, choose: Callable[[np.ndarray], int], model: SkillModel, normalizer: ObsNormalizer, h: int, device: str) -> None:
        self.choose, self.model, self.normalizer, self.h, self.device = choose, model, normalizer, h, device
        self.reset()

    def reset(self) -> None:
        self.step, self.skill = 0, 0

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.step % self.h == 0:
            self.skill = int(self.choose(obs))
        self.step += 1
        x = torch.as_tensor(self.normalizer(obs[None]), device=self.device)
        return self.model.skill_action(x, torch.tensor([self.skill], device=self.device))[0].cpu().numpy()


def greedy_chooser(tree: SoftDecisionTree, normalizer: ObsNormalizer, device: str) -> Callable[[np.ndarray], int]:
    @torch.no_grad()
    def choose(obs: np.ndarray) -> int:
        return int(tree(torch.as_tensor(normalizer(obs[None]), device=device)).argmax(dim=-1)[0])

    return choose


def cart_chooser(cart) -> Callable[[np.ndarray], int]:  # a fitted sklearn DecisionTreeClassifier
    return lambda obs: int(cart.predict(np.asarray(obs, dtype=np.float64)[None])[0])
