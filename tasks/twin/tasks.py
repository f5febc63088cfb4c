"""Simulated twins of the real-robot suite (paper Table II) on a MuJoCo myCobot 280 model
(tasks/twin/model.py; tasks/mycobot/README.md, "Simulated twins"): `target_grasp`, `high_shelf` and
`stacking`.

Importing this module does not import MuJoCo; `make_env` does.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from harness.errors import UserError
from harness.task_api import ExpertPolicy, Task
from tasks.rgb_variant import register_with_rgb

TWIN_IMAGE_SHAPE = (3, 128, 128)  # the wrist camera's RGB, as the real arm's rgb tasks (tasks/mycobot/tasks.py)


class TwinTask(Task):
    """A sim twin: its env class and expert class in tasks.twin.env / tasks.twin.experts."""

    suite = "sim_twin"
    max_step_reward = 1.0  # the twins' reward: 1 on success, else stage / number of stages (tasks/twin/env.py)
    env_class = ""
    expert_class = ""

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
        from tasks.twin import env

        return getattr(env, self.env_class)(horizon, self.image_shape)

    def make_expert(self) -> ExpertPolicy:
        from tasks.twin import experts

        return getattr(experts, self.expert_class)()

    def env_args(self, horizon: int) -> dict[str, Any]:
        import mujoco

        return (
            super().env_args(horizon)
            # "tasks/twin_model.py" (now tasks/twin/model.py) stays: env_args are written into the offline logs' HDF5
            | {"simulator": f"mujoco {mujoco.__version__}", "robot": "myCobot 280 twin (tasks/twin_model.py)", "control_hz": 10}
            | ({"image_shape": list(self.image_shape)} if self.image_shape else {})
        )


@register_with_rgb("target_grasp", TWIN_IMAGE_SHAPE)
class TargetGraspTwinTask(TwinTask):
    """Sim twin: grasp the target cube among two distractors, lift, turn and hold it (myCobot 280 model)."""

    paper_name = "Target Grasp"
    stage_names = ("reach", "grasp", "rotate")
    default_horizon = 80  # 8 s at 10 Hz; the clean expert succeeds after ~30 steps
    env_class = "TwinTargetGraspEnv"
    expert_class = "TwinTargetGraspExpert"


@register_with_rgb("high_shelf", TWIN_IMAGE_SHAPE)
class HighShelfTwinTask(TwinTask):
    """Sim twin: place the cube on the 4.5 cm shelf at the observed spot within 15 mm and 10 deg (myCobot 280 model)."""

    paper_name = "High-Shelf"
    stage_names = ("reach", "grasp", "transport", "place")
    default_horizon = 100  # 10 s at 10 Hz; the clean expert succeeds after ~37 steps
    env_class = "TwinHighShelfEnv"
    expert_class = "TwinHighShelfExpert"
    # medium: 30 logs put DT's step 0 in the calibration band (the profile's 100: 0.75; reports/calibration)
    budget_overrides = {"medium": {"dataset_episodes": 30}}


@register_with_rgb("stacking", TWIN_IMAGE_SHAPE)
class StackingTwinTask(TwinTask):
    """Sim twin: stack the green cube on the blue one, then the red one on the green (myCobot 280 model)."""

    paper_name = "Stacking"
    stage_names = ("reach", "grasp", "stack_one", "grasp_second", "stacked")
    default_horizon = 200
    env_class = "TwinStackingEnv"
    expert_class = "TwinStackingExpert"
    # medium: 300 logs put DT's step 0 in the calibration band (the profile's 100: 0.20 and 0.05; reports/calibration)
    budget_overrides = {"medium": {"dataset_episodes": 300}}
