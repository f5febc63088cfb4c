"""The robosuite task suite: Lift, Stack, NutAssemblySquare, Door and PickPlaceCan with a Panda
arm under robosuite's OSC_POSE controller (details and measured expert rates in tasks/README.md).

Importing this module does not import robosuite (about 1 s); that happens in `make_env`,
`env_args` and `check_available`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym

from harness.errors import UserError
from harness.primitive_view import PrimitiveView
from harness.registry import register_task
from harness.task_api import ExpertPolicy, Task
from tasks.robosuite import stages

ROBOMIMIC_ROBOSUITE_ENV_TYPE = 1  # robomimic's EnvType.ROBOSUITE_TYPE, stored in env_args["type"]


class RobosuiteTask(Task):
    """A robosuite environment name, its stage function and its scripted expert."""

    suite = "robosuite"
    # 1: episodes start as robomimic's reset_to restores them, demos carry model_file/ep_meta
    # (tasks/README.md, "Replay"); logs made before replay with drift and are made again
    logs_version = 1
    env_name: str = ""
    # robosuite's shaped rewards are normalised so that one step earns at most reward_scale (1.0,
    # robosuite's default, which the adapter keeps): the success step's reward
    max_step_reward = 1.0
    stage_fn: Callable[[Any], int] = staticmethod(stages.lift_stage)

    def check_available(self) -> None:
        from tasks.robosuite.env import import_robosuite

        try:
            robosuite = import_robosuite()
        except ImportError:
            raise UserError(f"task {self.name!r} needs robosuite: pip install 'robosuite==1.5.2' 'mujoco>=3.3,<3.4'") from None
        if not robosuite.__version__.startswith("1.5"):
            raise UserError(f"task {self.name!r} needs robosuite 1.5.x, found {robosuite.__version__}: pip install 'robosuite==1.5.2'")

    def make_env(self, horizon: int, **options: Any) -> gym.Env:
        if options:
            raise UserError(f"task {self.name!r}: unknown option(s) {sorted(options)} (it takes none)")
        self.check_available()
        from tasks.robosuite.env import RobosuiteEnv

        return RobosuiteEnv(self.env_name, horizon, self.stage_fn, len(self.stage_names))

    def goal_view(self, env: gym.Env) -> gym.Env:
        from tasks.robosuite.goals import make_goal_view

        return make_goal_view(self.name, env)

    def primitive_view(self, env: gym.Env) -> PrimitiveView:
        from tasks.robosuite.primitives import make_primitive_view

        return make_primitive_view(self.name, env)

    def env_args(self, horizon: int) -> dict[str, Any]:
        """robomimic's env_args layout (env_name, type, env_kwargs) plus the harness's fields."""
        self.check_available()
        from tasks.robosuite.env import OBS_KEYS, osc_pose_controller_config, robosuite_kwargs

        kwargs = robosuite_kwargs(self.env_name)
        env_name = kwargs.pop("env_name")
        return super().env_args(horizon) | {
            "env_name": env_name,
            "type": ROBOMIMIC_ROBOSUITE_ENV_TYPE,
            "env_kwargs": kwargs | {"controller_configs": osc_pose_controller_config()},
            "obs_keys": list(OBS_KEYS),
        }


@register_task("lift")
class LiftTask(RobosuiteTask):
    """Lift the cube 4 cm off the table."""

    paper_name = "Lift"
    env_name = "Lift"
    stage_names = stages.LIFT_STAGES
    stage_fn = staticmethod(stages.lift_stage)
    default_horizon = 100
    # medium's 100 logs put DT at 1.00 from pretraining on, with no room to show a better sampler;
    # 5 logs put it at 0.32 over 3 seeds (tasks/README.md, "Calibration")
    budget_overrides = {"medium": {"dataset_episodes": 5}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.robosuite.experts.lift import LiftExpert

        return LiftExpert()


@register_task("block_stack")
class BlockStackTask(RobosuiteTask):
    """Stack the red cube A on the green cube B."""

    paper_name = "BlockStack"
    env_name = "Stack"
    stage_names = stages.BLOCK_STACK_STAGES
    stage_fn = staticmethod(stages.block_stack_stage)
    default_horizon = 200

    # medium's 100 logs put DT at 1.00 from pretraining on; 30 logs put it at 0.53 at step 0 over
    # 3 seeds (tasks/README.md, "Calibration")
    budget_overrides = {"medium": {"dataset_episodes": 30}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.robosuite.experts.block_stack import BlockStackExpert

        return BlockStackExpert()


@register_task("nut_assembly")
class NutAssemblyTask(RobosuiteTask):
    """Fit the square nut onto the square peg (robomimic's "square")."""

    paper_name = "NutAsm"
    env_name = "NutAssemblySquare"
    stage_names = stages.NUT_ASSEMBLY_STAGES
    stage_fn = staticmethod(stages.nut_assembly_stage)
    default_horizon = 300
    # quick's 40 logs and 1,500 updates leave DT at 0 on this precision task (the main job ended at
    # 0.00 / 0.00 / 0.00); 200 logs and medium's 8,000 updates put it at 0.50 (tasks/README.md, "Calibration")
    budget_overrides = {"quick": {"dataset_episodes": 200, "offline_steps": 8000}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.robosuite.experts.nut_assembly import NutAssemblyExpert

        return NutAssemblyExpert()


@register_task("door_open")
class DoorOpenTask(RobosuiteTask):
    """Turn the lever handle and swing the latched door open past 0.3 rad."""

    paper_name = "DoorOpen"
    env_name = "Door"
    stage_names = stages.DOOR_OPEN_STAGES
    stage_fn = staticmethod(stages.door_open_stage)
    default_horizon = 200
    # medium's 100 logs put DT at 1.00 at step 0; no log count, mix, update count or horizon tried
    # puts it inside the band (a DT clones the door's one motion or not at all); 10 logs come closest:
    # 0.63 over 3 seeds, above the band's 0.6 (tasks/README.md, "Calibration")
    budget_overrides = {"medium": {"dataset_episodes": 10}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.robosuite.experts.door_open import DoorOpenExpert

        return DoorOpenExpert()


@register_task("pick_place")
class PickPlaceTask(RobosuiteTask):
    """Move the can from the left bin into its quadrant of the right bin (robomimic's "can")."""

    paper_name = "PickPlace"
    env_name = "PickPlaceCan"
    stage_names = stages.PICK_PLACE_STAGES
    stage_fn = staticmethod(stages.pick_place_stage)
    default_horizon = 250

    # medium's 100 logs (71 % of them successful) put DT at 1.00 at step 0; this mix (about 47 %
    # successful logs) puts it at 0.52 over 3 seeds (tasks/README.md, "Calibration")
    budget_overrides = {"medium": {"dataset_mix": {"expert": 0.2, "noisy": 0.2, "perturbed": 0.1, "early_stop": 0.3, "random": 0.2}}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.robosuite.experts.pick_place import PickPlaceExpert

        return PickPlaceExpert()
