"""The ManiSkill task suite (ManiSkill 3; CPU simulation by default, `--sim-backend gpu` for
ManiSkill's GPU PhysX, untested here): the paper's PickCube, PickYCB,
StackCube and TurnFaucet, plus the asset-free RotateValve and PegInsertionSide, which exercise
the same rare phases (initiating rotation, precise alignment) without downloads.

Each task is registered twice: `<name>` with state observations and `<name>_rgbd` with
proprioception + one 128x128 RGB-D camera (the paper's observations; layout in
tasks/maniskill/env.py and tasks/maniskill/README.md). `make_env(horizon, obs_mode=...)` also takes
the mode directly. Importing this module does not import ManiSkill (3 s, and it may be absent):
that happens in `check_available()` / `make_env()`.

`sim_options(sim_backend, render_backend)` resolves `harness run --sim-backend auto|cpu|gpu`
and `--render-backend auto|none|cpu|gpu` (auto: gpu where CUDA is available; rendering auto:
none for state observations, the sim backend's device for rgbd) into `make_env` options;
`make_vector_env(horizon, num_envs, sim_backend="gpu", ...)` gives ManiSkill's own batched
GPU environment (tasks/maniskill/vector_env.py) and None on the CPU backend.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym

from harness.errors import UserError
from harness.registry import register_task
from harness.task_api import ExpertPolicy, Task
from tasks.maniskill import stages
from tasks.maniskill import stages_batched as batched_stages

RGBD_IMAGE_SHAPE = (4, 128, 128)  # r, g, b, depth of one 128x128 camera (tasks/maniskill/env.py)


class ManiSkillTask(Task):
    """A ManiSkill environment id, its controller, stage function and scripted expert."""

    suite = "maniskill"
    max_step_reward = 1.0  # ManiSkill 3's default reward_mode, normalized_dense: each step's reward in [0, 1]
    env_id: str = ""
    control_mode: str = "pd_ee_delta_pose"
    obs_mode: str = "state"
    camera: str = "base_camera"
    make_kwargs: dict[str, Any] = {}
    stage_fn = staticmethod(stages.pick_cube_stage)
    batched_stage_fn = staticmethod(batched_stages.pick_cube_stages)  # per env of a batched env
    action_noise_scale = 0.5  # 0.1 m (0.1 rad) per action unit, twice robosuite's 0.05 m

    def sim_options(self, sim_backend: str = "cpu", render_backend: str = "auto") -> dict[str, Any]:
        import torch

        cuda = torch.cuda.is_available()
        sim = ("gpu" if cuda else "cpu") if sim_backend == "auto" else sim_backend
        if sim not in ("cpu", "gpu"):
            raise UserError(f"--sim-backend {sim_backend}: unknown (valid: auto, cpu, gpu)")
        if sim == "gpu" and not cuda:
            raise UserError(f"--sim-backend gpu: task {self.name!r} would simulate on ManiSkill's GPU PhysX and no CUDA device is available here (valid: auto, cpu)")
        render = render_backend
        if render == "auto":
            render = "none" if self.obs_mode == "state" else sim
        if render not in ("none", "cpu", "gpu"):
            raise UserError(f"--render-backend {render_backend}: unknown (valid: auto, none, cpu, gpu)")
        if render == "gpu" and not cuda:
            raise UserError("--render-backend gpu: no CUDA device is available here (valid: auto, none, cpu)")
        if render == "none" and self.obs_mode == "rgbd":
            raise UserError(f"--render-backend none: task {self.name!r} observes camera images (valid: auto, cpu, gpu)")
        return {"sim_backend": sim, "render_backend": render}

    def check_available(self) -> None:
        from tasks.maniskill.env import check_maniskill

        check_maniskill(self.env_id, self.name)

    def make_env(self, horizon: int, **options: Any) -> gym.Env:
        from tasks.maniskill.env import ManiSkillEnv, check_maniskill

        unknown = sorted(set(options) - {"obs_mode", "sim_backend", "render_backend"})
        if unknown:
            raise UserError(f"task {self.name!r}: unknown option(s) {unknown} (valid: obs_mode, sim_backend, render_backend)")
        check_maniskill(self.env_id, self.name)
        return ManiSkillEnv(
            self.env_id,
            horizon,
            self.stage_fn,
            len(self.stage_names),
            obs_mode=options.get("obs_mode", self.obs_mode),
            control_mode=self.control_mode,
            camera=self.camera,
            sim_backend=options.get("sim_backend", "cpu"),
            render_backend=options.get("render_backend"),
            make_kwargs=self.make_kwargs,
        )

    def make_vector_env(self, horizon: int, num_envs: int, **options: Any) -> gym.vector.VectorEnv | None:
        """ManiSkill's own batch of `num_envs` scenes on the GPU (one PhysX GPU simulation),
        behind the gymnasium VectorEnv API; None for the CPU backend or one env (the harness
        then vectorises `make_env`). Untested: no GPU was at hand where this was written."""
        unknown = sorted(set(options) - {"obs_mode", "sim_backend", "render_backend"})
        if unknown:
            raise UserError(f"task {self.name!r}: unknown option(s) {unknown} (valid: obs_mode, sim_backend, render_backend)")
        if num_envs <= 1 or options.get("sim_backend", "cpu") != "gpu":
            return None
        from tasks.maniskill.env import check_maniskill
        from tasks.maniskill.vector_env import ManiSkillVectorEnv

        check_maniskill(self.env_id, self.name)
        return ManiSkillVectorEnv(
            self.env_id,
            horizon,
            num_envs,
            self.batched_stage_fn,
            obs_mode=options.get("obs_mode", self.obs_mode),
            control_mode=self.control_mode,
            camera=self.camera,
            sim_backend="gpu",
            render_backend=options.get("render_backend"),
            make_kwargs=self.make_kwargs,
        )

    def env_args(self, horizon: int) -> dict[str, Any]:
        return super().env_args(horizon) | {
            "env_id": self.env_id,
            "obs_mode": self.obs_mode,
            "control_mode": self.control_mode,
            "sim_backend": "cpu",
            "make_kwargs": self.make_kwargs,
            "camera": self.camera if self.obs_mode == "rgbd" else None,
        }


def _register_both(name: str) -> Callable[[type[ManiSkillTask]], type[ManiSkillTask]]:
    """Register the class under `name` (state) and a `<name>_rgbd` variant (`--obs-mode rgbd`)."""

    def decorator(cls: type[ManiSkillTask]) -> type[ManiSkillTask]:
        cls.obs_variants = {"state": name, "rgbd": f"{name}_rgbd"}
        register_task(name)(cls)
        rgbd = type(f"{cls.__name__}RGBD", (cls,), {"obs_mode": "rgbd", "image_shape": RGBD_IMAGE_SHAPE, "__doc__": f"{cls.__doc__} (RGB-D observations)"})
        register_task(f"{name}_rgbd")(rgbd)
        return cls

    return decorator


@_register_both("pick_cube")
class PickCubeTask(ManiSkillTask):
    """PickCube-v1: grasp a 4 cm cube and bring it to a goal point in the air, robot static."""

    paper_name = "PickCube"
    env_id = "PickCube-v1"
    stage_names = stages.PICK_STAGES
    stage_fn = staticmethod(stages.pick_cube_stage)
    default_horizon = 50  # ManiSkill's own; the expert succeeds after ~20 steps

    def make_expert(self) -> ExpertPolicy:
        from tasks.maniskill.experts.pick import PickExpert

        return PickExpert(object_attr="cube")


@_register_both("pick_ycb")
class PickYCBTask(ManiSkillTask):
    """PickSingleYCB-v1: grasp a YCB object and bring it to a goal point (needs the `ycb` assets)."""

    paper_name = "PickYCB"
    env_id = "PickSingleYCB-v1"
    stage_names = stages.PICK_STAGES
    stage_fn = staticmethod(stages.pick_ycb_stage)
    batched_stage_fn = staticmethod(batched_stages.pick_ycb_stages)
    default_horizon = 100

    def make_expert(self) -> ExpertPolicy:
        from tasks.maniskill.experts.pick import PickExpert

        return PickExpert(object_attr="obj", grasp_depth=0.0)


@_register_both("stack_cube")
class StackCubeTask(ManiSkillTask):
    """StackCube-v1: stack the red cube on the green one and let go (Panda without wrist camera)."""

    paper_name = "StackCube"
    env_id = "StackCube-v1"
    make_kwargs = {"robot_uids": "panda"}
    stage_names = stages.STACK_STAGES
    stage_fn = staticmethod(stages.stack_cube_stage)
    batched_stage_fn = staticmethod(batched_stages.stack_cube_stages)
    default_horizon = 100  # ManiSkill's is 50; the expert needs 35-55 steps
    # medium's 100 logs (53 % successful) put DT at 0.05 at step 0, 200 at 0.20; this mix (83 %
    # successful, no early-stopped or random logs) puts it at 0.43 over 3 seeds (reports/calibration)
    budget_overrides = {"medium": {"dataset_mix": {"expert": 0.6, "noisy": 0.3, "perturbed": 0.1}}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.maniskill.experts.stack import StackExpert

        return StackExpert()


@_register_both("turn_faucet")
class TurnFaucetTask(ManiSkillTask):
    """TurnFaucet-v1: turn a PartNet-Mobility faucet handle (needs the `partnet_mobility_faucet` assets)."""

    paper_name = "TurnFaucet"
    env_id = "TurnFaucet-v1"
    stage_names = stages.FAUCET_STAGES
    stage_fn = staticmethod(stages.turn_faucet_stage)
    batched_stage_fn = staticmethod(batched_stages.turn_faucet_stages)
    default_horizon = 200

    def make_expert(self) -> ExpertPolicy:
        raise UserError(
            "task 'turn_faucet' has no scripted expert yet (its faucets could not be downloaded where this suite was written): "
            "give your own logs with harness run --dataset FILE.hdf5 (robomimic layout, see tasks/maniskill/README.md)"
        )


@_register_both("peg_insertion")
class PegInsertionTask(ManiSkillTask):
    """PegInsertionSide-v1: grasp a peg and insert it sideways into a hole with 3 mm clearance."""

    paper_name = "PegInsertionSide"
    env_id = "PegInsertionSide-v1"
    stage_names = stages.PEG_STAGES
    stage_fn = staticmethod(stages.peg_insertion_stage)
    batched_stage_fn = staticmethod(batched_stages.peg_insertion_stages)
    default_horizon = 200  # ManiSkill's is 100; the expert needs 50-115 steps
    # Below the band with every setting tried (DT at 0.00-0.10 at step 0); this one of the six has
    # 32,000 updates' step-0 return (75.3 against 76.0) at half their cost (reports/calibration/README.md)
    budget_overrides = {"medium": {"dataset_mix": {"expert": 0.6, "noisy": 0.3, "perturbed": 0.1}, "offline_steps": 16000}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.maniskill.experts.peg import PegInsertionExpert

        return PegInsertionExpert()


@_register_both("rotate_valve")
class RotateValveTask(ManiSkillTask):
    """RotateValveLevel0-v1: turn the 3-spoke valve by pi/2 with the three-finger D'Claw hand (joint-delta control).

    Level 0 (success at pi/2) stands in for the paper's "initiating rotation" phase: one or two
    synchronised push strokes of the three fingertips (tasks/maniskill/experts/valve.py)."""

    paper_name = "RotateValve"
    env_id = "RotateValveLevel0-v1"
    control_mode = "pd_joint_delta_pos"
    stage_names = stages.VALVE_STAGES
    stage_fn = staticmethod(stages.rotate_valve_stage)
    batched_stage_fn = staticmethod(batched_stages.rotate_valve_stages)
    default_horizon = 150  # ManiSkill's is 80; the expert needs 50-125 steps (one or two push strokes), 131 at most with noise
    # medium's 100 logs put DT at 0.80 at step 0, above the band; 20 logs put it at 0.57 over 3 seeds
    # (reports/calibration)
    budget_overrides = {"medium": {"dataset_episodes": 20}}

    def make_expert(self) -> ExpertPolicy:
        from tasks.maniskill.experts.valve import ValveExpert

        return ValveExpert()
