"""What a task adapter offers the harness (DESIGN.md, "Contracts": Task; DESIGN.md is the
project's design document, kept beside the repository at ../shared/DESIGN.md, not in it).

A task is registered with `@register_task(name)` on a `Task` subclass. Its environment is a
`gymnasium.Env` with:

- flat float32 observations (a Box), Box actions in [-1, 1];
- `info["success"]` (bool): the simulator's own success check at this step;
- `info["stage"]` (int): the stage label phi of this step, an index into `Task.stage_names`,
  computed from privileged simulator state;
- seeded `reset(seed=...)`: the same seed gives the same initial state and observation;
- `truncated=True` at the horizon given to `make_env`; `terminated` is False unless the
  task has a real terminal state (success does not end an episode: the protocol measures
  both `success_once` and `success_at_end`; a budget with `end_on_success` ends episodes at
  their first success in the harness, around the task's env: harness/protocol/episode_end.py);
- `env.unwrapped.get_state() -> np.ndarray`: the flattened simulator state (stored as
  `states` in the offline logs, as robomimic does).
"""

from __future__ import annotations

import abc
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from harness.primitive_view import PrimitiveView


class HardwareStopped(RuntimeError):
    """A task stopped its hardware for safety (e.g. the real arm's `ArmStopped`). The harness ends
    the whole launch on it: no later job of the launch starts (harness/launch/job_file.py)."""


class ExpertPolicy(Protocol):
    """A scripted, closed-loop expert. It may read privileged state through `env.unwrapped`.

    Closed-loop matters: the offline-log generator perturbs the expert (action noise,
    random segments, early stops) and the expert must recover from wherever it ends up.
    """

    def reset(self, env: gym.Env, rng: np.random.Generator) -> None: ...

    def act(self, obs: np.ndarray, env: gym.Env) -> np.ndarray: ...


class Task(abc.ABC):
    """A task adapter. Subclasses set the class attributes and implement `make_env`."""

    name: str = ""
    suite: str = ""  # "robosuite", "maniskill", "real"
    paper_name: str = ""  # the column label in the paper's tables, e.g. "NutAsm"
    stage_names: tuple[str, ...] = ()
    default_horizon: int = 200
    # Observation modes: mode -> the registered task name that gives it (`harness run
    # --obs-mode`). Empty means one mode, "state", under the task's own name.
    obs_variants: dict[str, str] = {}
    # For image observations: (C, H, W) of the image, which is the *last* part of the flat
    # observation vector (proprioception first). None for vector-only observations.
    image_shape: tuple[int, int, int] | None = None
    # Multiplies the sigma of the `noisy` quality level of the offline logs: robosuite's
    # OSC actions move 5 cm per unit, ManiSkill's 10 cm, so the same sigma is twice the jitter.
    action_noise_scale: float = 1.0
    # The version of the env behaviour the task's offline logs are made with: bumped when a change
    # alters the rollouts (or what a log file holds), it joins the logs' file name, so caches made
    # before are made again instead of reused. 0 keeps the names the logs had before it existed.
    logs_version: int = 0
    # The largest reward one env step can return (the task's reward bound), or None where the task
    # does not know one. The harness offers `max_step_reward · horizon` to methods as the largest
    # return an episode can attain (TaskInfo.max_return): e.g. the DT caps its rollout target there.
    max_step_reward: float | None = None
    # One physical device behind every env of the task (a real robot): at most one env exists at a
    # time, so a run trains and evaluates through one env, episode after episode (no vector env),
    # and `harness run` refuses more than one job, eval worker or process at once (and the
    # Slurm/Ray launchers) for it (harness/launch/single_instance.py).
    single_instance: bool = False
    # The task's calibration of budget profiles: profile name -> fields that replace the profile's
    # for this task's runs (only CALIBRATED_FIELDS of harness/protocol/budget.py: the logs' size
    # and mix, offline steps, horizon), e.g. {"medium": {"offline_steps": 12000}}. Every method
    # run on the task gets the same fields; the run's config.json records the budget it ran
    # (`Budget.for_task`). Empty: every profile as budgets.yaml has it.
    budget_overrides: dict[str, dict[str, Any]] = {}

    @abc.abstractmethod
    def make_env(self, horizon: int, **options: Any) -> gym.Env:
        """A fresh environment with the given horizon (options are task-specific)."""

    @abc.abstractmethod
    def make_expert(self) -> ExpertPolicy:
        """The scripted expert that produces the task's shared offline logs."""

    def make_vector_env(self, horizon: int, num_envs: int, **options: Any) -> gym.vector.VectorEnv | None:
        """The task's own vector of `num_envs` evaluation envs (e.g. one GPU-simulated batch), or
        None (the default): the harness then builds gymnasium's Sync/AsyncVectorEnv over
        `make_env`. Each sub-env must follow the env contract above, reset with its own seed from
        `reset(seed=[...])`, report `info["success"]`/`info["stage"]` per sub-env and end each
        episode at its own horizon (harness/protocol/vector_evaluation.py; the evaluator itself ends an
        episode at its first success when the budget has `end_on_success`)."""
        return None

    def env_args(self, horizon: int) -> dict[str, Any]:
        """JSON-able description of the environment, stored as the logs' `env_args`."""
        return {"task": self.name, "suite": self.suite, "horizon": horizon}

    def obs_modes(self) -> dict[str, str]:
        """Observation mode -> registered task name (at least {"state": self.name})."""
        return dict(self.obs_variants) or {"state": self.name}

    def check_available(self) -> None:
        """Raise harness.errors.UserError with a one-line fix if the task cannot run here."""
        return None

    def acknowledge_stop(self) -> str | None:
        """Clear a latched safety stop of the task's hardware (`harness run/data --acknowledge-stop`),
        which otherwise makes `check_available` refuse; return the line saying what was cleared, or
        None when nothing was latched (the default: no hardware)."""
        return None

    def sim_options(self, sim_backend: str = "cpu", render_backend: str = "auto") -> dict[str, Any]:
        """`make_env` options for `harness run --sim-backend/--render-backend` (auto|cpu|gpu,
        auto|none|cpu|gpu), with no `auto` left: they are recorded with the run's device. A task
        that simulates on the CPU only (the default) accepts cpu/auto and its own rendering, and
        returns {}; anything else is a UserError naming the choices."""
        from harness.errors import UserError

        if sim_backend not in ("auto", "cpu"):
            raise UserError(f"--sim-backend {sim_backend}: task {self.name!r} simulates on the CPU only (valid: auto, cpu)")
        if render_backend != "auto":
            raise UserError(f"--render-backend {render_backend}: task {self.name!r} chooses its own rendering (valid: auto)")
        return {}

    def goal_view(self, env: gym.Env) -> gym.Env:
        """A goal-conditioned view (dict obs observation/achieved_goal/desired_goal, with a
        vectorised `compute_reward`) for HER-style methods. Not every task offers one."""
        raise NotImplementedError(f"task {self.name!r} offers no goal-conditioned view")

    def primitive_view(self, env: gym.Env) -> PrimitiveView:
        """End-effector layout, workspace and affordance keypoints of `env` for primitive-based
        methods (MAPLE; harness/primitive_view.py). Not every task offers one."""
        raise NotImplementedError(f"task {self.name!r} offers no primitive view")


def offers_view(task: Task, view: str) -> bool:
    """Whether `task` implements the optional view `view` ("goal_view", "primitive_view")."""
    return getattr(type(task), view) is not getattr(Task, view)
