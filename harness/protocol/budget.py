"""Budget profiles (smoke / quick / medium / medium_long / paper / credibility) loaded from `harness/protocol/budgets.yaml`."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from importlib import resources
from typing import Any

import yaml

from harness.errors import UserError, unknown_choice

QUALITY_LEVELS = ("expert", "noisy", "perturbed", "early_stop", "random")
# The fields a task may calibrate for itself (`Task.budget_overrides`): what the logs and the
# pretraining are; the online phase and the evaluations stay the profile's on every task.
CALIBRATED_FIELDS = ("dataset_episodes", "dataset_mix", "offline_steps", "horizon")
SUCCESS_CREDITS = ("none", "remaining")  # the reward of a step that ends an episode on success (harness/protocol/episode_end.py)


@dataclass(frozen=True)
class Budget:
    """The protocol every method of a comparison shares (see budgets.yaml for the fields)."""

    name: str
    dataset_episodes: int
    dataset_mix: dict[str, float]
    dataset_seed: int
    offline_steps: int
    online_steps: int
    eval_every: int
    eval_episodes: int
    eval_seed_base: int = 100_000
    final_eval_episodes: int | None = None  # the last evaluation's episodes; None: eval_episodes, as every other evaluation
    horizon: int | dict[str, int] | None = None
    end_on_success: bool = False  # the episode also ends at its first success (harness/protocol/episode_end.py)
    success_credit: str = "none"  # none | remaining: the success step also earns max_step_reward * (horizon - t)
    method_configs: str | None = None  # the methods' `budgets:` section its runs use (None: the profile's own name)
    extra: dict[str, Any] = field(default_factory=dict)

    def horizon_for(self, task_name: str, task_default: int) -> int:
        if self.horizon is None:
            return task_default
        if isinstance(self.horizon, int):
            return self.horizon
        return int(self.horizon.get(task_name, task_default))

    @property
    def config_section(self) -> str:
        """The `budgets:` section of the method configs (methods/configs/*.yaml) this profile's runs use."""
        return self.method_configs or self.name

    def eval_points(self) -> list[int]:
        """Nominal env-step counts at which evaluations happen: 0, every eval_every, the end."""
        points = list(range(0, self.online_steps, self.eval_every))
        return points + [self.online_steps]

    @property
    def final_episodes(self) -> int:
        """Episodes of the last evaluation (the headline's): final_eval_episodes, else eval_episodes."""
        return self.eval_episodes if self.final_eval_episodes is None else int(self.final_eval_episodes)

    def eval_seeds(self, final: bool = False) -> list[int]:
        """Reset seeds of an evaluation: eval_seed_base + i for its episodes i. The last evaluation
        (`final`) has final_episodes of them, so its first eval_episodes are every other one's."""
        episodes = self.final_episodes if final else self.eval_episodes
        return [self.eval_seed_base + i for i in range(episodes)]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def for_task(self, task: Any) -> Budget:
        """This profile as `task`'s runs get it: its `budget_overrides` for this profile applied
        (CALIBRATED_FIELDS only, checked like the profiles; a bad one is a one-line UserError).
        The same profile when the task has none, so calling it twice changes nothing."""
        overrides = dict(getattr(task, "budget_overrides", {}).get(self.name) or {})
        if not overrides:
            return self
        where = f"task {getattr(task, 'name', task)!r}'s budget_overrides for {self.name!r}"
        bad = sorted(set(overrides) - set(CALIBRATED_FIELDS))
        if bad:
            raise UserError(f"{where}: field(s) {bad} cannot be calibrated per task (valid: {', '.join(CALIBRATED_FIELDS)})")
        horizon = overrides.get("horizon")
        if "horizon" in overrides and (isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1):
            raise UserError(f"{where}: horizon {horizon!r} is not an int >= 1")
        try:
            return self.with_fields(**overrides)
        except UserError as exc:
            raise UserError(f"{where}: {exc}") from None

    def with_fields(self, **changes: Any) -> Budget:
        """This profile with some fields changed, checked as budgets.yaml's profiles are
        (UserError): a budget built in code, for tests and benchmarks. It keeps the profile's
        name (run ids depend on spec and overrides only), so it is not a new protocol: the
        profiles in budgets.yaml are."""
        raw = {k: v for k, v in self.to_dict().items() if k not in ("name", "extra")} | changes
        return _check(self.name, raw)


def _check(name: str, raw: dict[str, Any]) -> Budget:
    known = set(Budget.__dataclass_fields__) - {"name", "extra"}
    unknown = set(raw) - known
    if unknown:
        raise UserError(f"budget {name!r}: unknown field(s) {sorted(unknown)} (valid: {sorted(known)})")
    try:
        budget = Budget(name=name, **raw)
    except TypeError as exc:
        raise UserError(f"budget {name!r}: {exc}") from None
    for key in ("dataset_episodes", "online_steps", "eval_every", "eval_episodes"):
        if int(getattr(budget, key)) < 1:
            raise UserError(f"budget {name!r}: {key} must be >= 1, got {getattr(budget, key)}")
    final = budget.final_eval_episodes
    if final is not None and (isinstance(final, bool) or not isinstance(final, int) or final < 1):
        raise UserError(f"budget {name!r}: final_eval_episodes {final!r} is not an int >= 1 (valid: null for eval_episodes, or e.g. 100)")
    if budget.offline_steps < 0:
        raise UserError(f"budget {name!r}: offline_steps must be >= 0")
    bad = set(budget.dataset_mix) - set(QUALITY_LEVELS)
    if bad:
        raise UserError(f"budget {name!r}: unknown quality level(s) {sorted(bad)} (valid: {', '.join(QUALITY_LEVELS)})")
    total = sum(budget.dataset_mix.values())
    if abs(total - 1.0) > 1e-6:
        raise UserError(f"budget {name!r}: dataset_mix fractions sum to {total}, expected 1")
    if not isinstance(budget.end_on_success, bool):
        raise UserError(f"budget {name!r}: end_on_success {budget.end_on_success!r} is not a bool (valid: true, false)")
    if budget.success_credit not in SUCCESS_CREDITS:
        raise UserError(f"budget {name!r}: unknown success_credit {budget.success_credit!r} (valid: {', '.join(SUCCESS_CREDITS)})")
    if budget.success_credit != "none" and not budget.end_on_success:
        raise UserError(f"budget {name!r}: success_credit {budget.success_credit!r} needs end_on_success: true (valid with end_on_success false: none)")
    return budget


def load_budgets(text: str | None = None) -> dict[str, Budget]:
    """The profiles of harness/protocol/budgets.yaml (or of the YAML `text`, e.g. a test's), each checked."""
    if text is None:
        text = resources.files("harness.protocol").joinpath("budgets.yaml").read_text()
    raw = yaml.safe_load(text)
    budgets = {name: _check(name, fields) for name, fields in raw.items()}
    for budget in budgets.values():
        if budget.method_configs is not None and budget.method_configs not in budgets:
            raise UserError(f"budget {budget.name!r}: method_configs {budget.method_configs!r} is not a profile (valid: {', '.join(budgets)})")
    return budgets


def get_budget(name: str, task: Any = None) -> Budget:
    """The profile `name`; with a `task` (a Task), as that task's runs get it (`Budget.for_task`)."""
    budgets = load_budgets()
    if name not in budgets:
        raise unknown_choice("budget", name, budgets)
    return budgets[name] if task is None else budgets[name].for_task(task)
