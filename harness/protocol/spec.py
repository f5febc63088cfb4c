"""RunSpec: what one run is (method, task, seed, budget, overrides) and its stable id."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from harness.errors import UserError


@dataclass(frozen=True)
class RunSpec:
    """One run. `overrides` are `--set key=value` pairs, already type-checked, sorted by key."""

    method: str
    task: str
    seed: int
    budget: str = "quick"
    overrides: tuple[tuple[str, Any], ...] = ()

    @property
    def variant(self) -> str:
        """`default`, or a short stable hash of the overrides (so sweeps get their own folders)."""
        if not self.overrides:
            return "default"
        blob = json.dumps([list(kv) for kv in self.overrides], sort_keys=True, default=str)
        return "set-" + hashlib.sha256(blob.encode()).hexdigest()[:10]

    @property
    def run_id(self) -> str:
        """Stable across processes and machines: budget/task/method/variant/seedN."""
        return f"{self.budget}/{self.task}/{self.method}/{self.variant}/seed{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "task": self.task,
            "seed": self.seed,
            "budget": self.budget,
            "overrides": {k: v for k, v in self.overrides},
            "run_id": self.run_id,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        overrides = tuple(sorted(dict(data.get("overrides", {})).items()))
        return cls(data["method"], data["task"], int(data["seed"]), data["budget"], overrides)


def parse_seeds(text: str) -> list[int]:
    """`3` -> [3]; `0-4` -> [0..4]; `0,2,5` -> [0, 2, 5]."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise UserError(f"bad seed range {part!r}: end {hi} is before start {lo} (write e.g. 0-4)")
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise UserError(f"bad seeds {text!r} (valid forms: 3, 0-4, 0,2,5)") from None
    if any(s < 0 for s in seeds):
        raise UserError(f"bad seeds {text!r}: seeds must be >= 0")
    return sorted(set(seeds))
