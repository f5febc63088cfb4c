"""What a run does with its device beyond `--device`: determinism, the simulator's backends
(tasks that offer them, e.g. ManiSkill), and whether a resume may change device.

A plain dataclass that travels in job files (to Slurm and Ray nodes) and reaches `run_one`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from harness.errors import unknown_choice

DEVICES = ("auto", "cpu", "cuda")
SIM_BACKENDS = ("auto", "cpu", "gpu")
RENDER_BACKENDS = ("auto", "none", "cpu", "gpu")


@dataclass(frozen=True)
class DeviceOptions:
    deterministic: bool | None = None  # None: on for cpu, off for cuda (harness/protocol/determinism.py)
    sim_backend: str = "cpu"  # auto: gpu where CUDA is available (tasks that simulate on a GPU)
    render_backend: str = "auto"  # auto: the task's own choice for its observations
    allow_device_change: bool = False  # a partial run may resume on another device / sim backend

    def check(self) -> None:
        """UserError on a value outside the choices (before anything is launched)."""
        if self.sim_backend not in SIM_BACKENDS:
            raise unknown_choice("sim backend", self.sim_backend, SIM_BACKENDS)
        if self.render_backend not in RENDER_BACKENDS:
            raise unknown_choice("render backend", self.render_backend, RENDER_BACKENDS)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> DeviceOptions:
        data = data or {}
        return cls(**{k: v for k, v in data.items() if k in cls.__dataclass_fields__})
