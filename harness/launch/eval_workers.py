"""How many evaluation subprocesses each job of a grid gets (`harness run --eval-workers N|auto`).

A job's share of the cores: on the local launcher the machine's cores divided by the jobs that
run at once (min(--workers, pending jobs)); on Slurm the job's cpus per task; on Ray its CPUs per
job. `auto` takes that share; an explicit N above it is lowered to it (eval workers × concurrent
jobs ≤ cores), with a note, unless `--eval-oversubscribe` says otherwise. Eval workers never
change the records, so they are not part of the run id.
"""

from __future__ import annotations

from harness.errors import UserError


def parse_eval_workers(text: str | int) -> int | None:
    """An integer >= 1, or None for `auto`."""
    if str(text).strip().lower() == "auto":
        return None
    try:
        value = int(str(text))
    except ValueError:
        raise UserError(f"--eval-workers {text!r}: expected a number >= 1 or auto") from None
    if value < 1:
        raise UserError(f"--eval-workers {value}: must be >= 1 (or auto)")
    return value


def cores_per_job(launcher: str, cores: int, concurrent_jobs: int, slurm_cpus: int = 1, ray_cpus: float = 1.0) -> int:
    if launcher == "slurm":
        return max(1, int(slurm_cpus))
    if launcher == "ray":
        return max(1, int(ray_cpus))
    return max(1, cores // max(1, concurrent_jobs))


def eval_workers_per_job(requested: int | None, share: int, oversubscribe: bool = False) -> tuple[int, str]:
    """(eval workers, a note when an explicit request was lowered)."""
    if requested is None:
        return share, ""
    if requested > share and not oversubscribe:
        return share, f"--eval-workers {requested}: lowered to {share} per job (eval workers × concurrent jobs ≤ cores; --eval-oversubscribe keeps {requested})"
    return requested, ""
