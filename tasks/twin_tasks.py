"""Simulated twins of the real-robot suite (paper Table II) on a MuJoCo myCobot 280 model
(tasks/twin_model.py; tasks/REAL.md, "Simulated twins"). Only Target Grasp exists so far
(`target_grasp`); High-Shelf and Stacking twins are not built yet.

Importing this module does not import MuJoCo; `make_env` does.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from harness.errors import UserError
from harness.registry import register_task
from harness.task_api import ExpertPolicy, Task


@register_task("target_grasp")
class TargetGraspTwinTask(Task):
    """Sim twin: grasp the target cube among two distractors, lift, turn and hold it (myCobot 280 model)."""

    suite = "sim_twin"
    paper_name = "Target Grasp"
    stage_names = ("reach", "grasp", "rotate")
    default_horizon = 80  # 8 s at 10 Hz; the clean expert succeeds after ~30 steps

    def check_available(self) -> None:
        try:
            import mujoco
        except ImportError:
            raise UserError(f"task {self.name!r} needs MuJoCo: pip install 'mujoco>=3.3,<3.4'") from None
        if not mujoco.__version__.startswith("3."):
            raise UserError(f"task {self.name!r} needs MuJoCo 3.x, found {mujoco.__version__}")

    def make_env(self, horizon: int, **options: Any) -> gym.Env:
        if options:
            raise UserError(f"task {self.name!r}: unknown option(s) {sorted(options)} (it takes none)")
        self.check_available()
        from tasks.twin_env import TwinTargetGraspEnv

        return TwinTargetGraspEnv(horizon)

    def make_expert(self) -> ExpertPolicy:
        from tasks.experts.twin_target_grasp import TwinTargetGraspExpert

        return TwinTargetGraspExpert()

    def env_args(self, horizon: int) -> dict[str, Any]:
        import mujoco

        return super().env_args(horizon) | {"simulator": f"mujoco {mujoco.__version__}", "robot": "myCobot 280 twin (tasks/twin_model.py)", "control_hz": 10}
