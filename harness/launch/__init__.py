"""Launching a grid of runs: `launch_jobs(specs, launcher, workers, ...) -> [JobOutcome]`.

Every job becomes a job file (see job_file.py) and runs through one launcher:

- `local` (default): a process pool on this machine (local_pool.py), `--workers` processes
  (default: the CPU count), each with cores ÷ jobs at once torch threads (threads_per_job.py;
  `--threads-per-job N` sets it);
- `slurm`: a submitit job array (slurm.py), options from `launchers/slurm_<profile>.yaml`
  and the command line, requeue on preemption;
- `ray`: Ray core tasks (ray_launcher.py), on `--ray-address` / $RAY_ADDRESS or a local instance,
  booking `--ray-cpus` CPUs and `--ray-gpus` GPUs (fractions allowed) per job.

GPU requests, profiles and threads are described in launchers/README.md.

A single-instance task (a real arm) runs one job at a time on the local launcher only
(single_instance.py), and a job whose hardware stopped for safety ends the launch (job_file.py).

Finished runs are skipped before anything is launched, partial ones resume, a failing job
never stops the others, and every job ends as one JobOutcome (outcomes.py).
"""

from __future__ import annotations

from rich.console import Console

from harness.launch.grid import LAUNCHERS, check_launcher, default_workers, launch_jobs, sigterm_as_interrupt
from harness.launch.outcomes import (
    DONE_NOW,
    FAILED,
    INTERRUPTED,
    NOT_STARTED,
    SKIPPED,
    JobOutcome,
    LaunchInterrupted,
    count_states,
    exit_code,
    outcomes_table,
    records_line,
    resumable_table,
)
from harness.launch.slurm import SlurmOptions

__all__ = [
    "DONE_NOW",
    "FAILED",
    "INTERRUPTED",
    "LAUNCHERS",
    "NOT_STARTED",
    "SKIPPED",
    "JobOutcome",
    "LaunchInterrupted",
    "SlurmOptions",
    "check_launcher",
    "count_states",
    "default_workers",
    "exit_code",
    "launch_jobs",
    "outcomes_table",
    "records_line",
    "print_outcomes",
    "resumable_table",
    "sigterm_as_interrupt",
]


def print_outcomes(console: Console, outcomes: list[JobOutcome]) -> int:
    """Print the outcome table; return the exit code (1 if some job failed)."""
    console.print(outcomes_table(outcomes, width=console.width))
    where = records_line(outcomes)
    if where:
        console.print(where, soft_wrap=True, highlight=False, markup=False)
    failed = [o for o in outcomes if o.state == FAILED]
    if failed:
        console.print(f"[red]{len(failed)} of {len(outcomes)} job(s) failed[/]: their records (log.txt, status.json) say why; rerun the same command to retry them (finished runs are skipped)")
    return exit_code(outcomes)
