"""Grid expansion: methods x tasks x seeds -> RunSpecs (what --dry-run shows)."""

from __future__ import annotations

from pathlib import Path

from harness.errors import UserError, UserErrors
from harness.method_config import parse_overrides, resolve_config
from harness.protocol.budget import get_budget
from harness.protocol.episode_end import check_episode_end
from harness.protocol.spec import RunSpec, parse_seeds
from harness.records.store import RunStore
from harness.registry import get_method, get_task, task_name_for_obs_mode, task_names
from harness.task_api import offers_view


def split_list(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def expand_jobs(methods: str, tasks: str, seeds: str, budget: str, overrides: list[str], obs_mode: str | None = None) -> list[RunSpec]:
    """Validates every name first (unknown method/task/budget/obs mode/--set key -> UserError),
    then every job's resolved config with its method's `check_config` (a bad --set value, e.g.
    `H=0` or `eta=2`, -> UserError): nothing is written or launched for a grid with a bad job.

    `obs_mode` picks each task's registered variant for that observation mode
    (`pick_cube` + rgbd -> `pick_cube_rgbd`), which is then the run's task and part of its id.
    """
    errors = UserErrors()  # every bad name of the command in one line, not one per try
    errors.check(get_budget, budget)
    method_names = split_list(methods)
    for name in method_names:
        errors.check(get_method, name)
    task_names = [errors.check(task_name_for_obs_mode, name, obs_mode) for name in split_list(tasks)]
    seed_list = errors.check(parse_seeds, seeds)
    errors.raise_any()
    parsed = {m: errors.check(parse_overrides, m, overrides) for m in method_names}
    errors.raise_any()
    for m in method_names:  # the config depends on method, task and budget, not on the seed
        for t in task_names:
            errors.check(check_job_config, m, t, budget, parsed[m])
    errors.raise_any()
    return [RunSpec(m, t, s, budget, parsed[m]) for m in method_names for t in task_names for s in seed_list]


def check_job_config(method: str, task: str, budget: str, overrides: tuple) -> None:
    get_method(method).check_config(resolve_config(method, task, budget, overrides))
    check_task_views(method, task)
    check_episode_end(get_budget(budget), get_task(task))  # e.g. success_credit remaining on a task without max_step_reward


def check_task_views(method: str, task: str) -> None:
    """A method that needs an optional task view (`Method.required_task_views`, e.g. MAPLE's
    primitive_view) on a task that offers none -> UserError naming the tasks that do."""
    for view in getattr(get_method(method), "required_task_views", ()):
        if not offers_view(get_task(task), view):
            offering = [name for name in task_names() if offers_view(get_task(name), view)]
            raise UserError(f"method {method!r} needs a task with a {view}; task {task!r} has none (valid: {', '.join(offering)})")


def job_states(specs: list[RunSpec], results: Path | str) -> list[tuple[RunSpec, str]]:
    store = RunStore(results)
    return [(spec, store.folder(spec).state()) for spec in specs]
