"""CART distillation of the high-level policy: a scikit-learn decision tree state -> skill, fit to the
soft policy's greedy skills, and its agreement with them on held-out states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.tree import DecisionTreeClassifier, export_text


@dataclass
class Distilled:
    tree: DecisionTreeClassifier
    train_agreement: float  # fraction of the fitting states where the tree picks the soft policy's skill
    heldout_agreement: float  # the same on the held-out states
    train_states: int
    heldout_states: int

    def text(self, feature_names: list[str]) -> str:
        return export_text(self.tree, feature_names=feature_names, show_weights=False)


def feature_names(env, obs_dim: int) -> list[str]:
    """Names of the flat observation's entries for the exported tree: `key[i]` where the env lists
    its observation keys and their sizes (`obs_keys`, `obs_key_sizes`, as the robosuite and ManiSkill
    adapters do), otherwise `obs[i]`."""
    keys, sizes = getattr(env.unwrapped, "obs_keys", None), getattr(env.unwrapped, "obs_key_sizes", None)
    if keys is None or sizes is None or sum(sizes) != obs_dim:
        return [f"obs[{i}]" for i in range(obs_dim)]
    return [f"{key}[{i}]" for key, size in zip(keys, sizes, strict=True) for i in range(size)]


def distill(states: np.ndarray, skills: np.ndarray, max_depth: int, heldout_fraction: float, seed: int) -> Distilled:
    """Fit CART (depth <= max_depth) on a random (1 - heldout_fraction) of the states; measure the rest."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(states))
    n_heldout = int(round(heldout_fraction * len(states))) if len(states) > 1 else 0
    heldout, train = order[:n_heldout], order[n_heldout:]
    tree = DecisionTreeClassifier(max_depth=max_depth, random_state=seed).fit(states[train], skills[train])
    agree = lambda idx: float(np.mean(tree.predict(states[idx]) == skills[idx])) if len(idx) else float("nan")  # noqa: E731
    return Distilled(tree, agree(train), agree(heldout), len(train), len(heldout))
