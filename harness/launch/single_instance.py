"""Launch limits of single-instance tasks (`Task.single_instance`: one physical device, e.g. a
real arm): one process drives it, one job at a time, evaluated through one env.

`single_instance_limits` is checked by `harness run` before anything runs: for a grid with such a
task, `--workers` and `--eval-workers` default to 1 and more is refused, as are the Slurm and Ray
launchers (their jobs would open the device from several processes or machines); each refusal is
one line (UserError, exit 2). The device's own lock (e.g. the myCobot's port lock) still refuses
a second process that gets past this, such as a second shell.
"""

from __future__ import annotations

from collections.abc import Iterable

from harness.errors import UserError


def single_instance_tasks(task_names: Iterable[str]) -> list[str]:
    from harness.registry import get_task

    return sorted({name for name in task_names if get_task(name).single_instance})


def single_instance_limits(task_names: Iterable[str], launcher: str, workers: int | None, eval_workers: int | None) -> tuple[int | None, int | None]:
    """(workers, eval_workers) for the launch: unchanged without a single-instance task, else both 1
    (None, the default / auto, becomes 1); anything more, or a launcher other than local, raises."""
    tasks = single_instance_tasks(task_names)
    if not tasks:
        return workers, eval_workers
    what = f"task {', '.join(tasks)} drives one physical device, which one process commands at a time"
    if launcher != "local":
        raise UserError(f"--launcher {launcher}: {what} (valid: local)")
    if workers is not None and workers > 1:
        raise UserError(f"--workers {workers}: {what} (valid: 1)")
    if eval_workers is not None and eval_workers > 1:
        raise UserError(f"--eval-workers {eval_workers}: {what} (valid: 1)")
    return 1, 1
