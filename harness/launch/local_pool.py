"""The `local` launcher: a process pool on this machine, one job per worker at a time.

Workers come from a `forkserver` context whose server has imported the harness (and torch)
once, so each worker starts in milliseconds and no worker is forked from a process that has
run torch. Each worker gets HARNESS_QUIET=1 (no per-run bars) and HARNESS_TORCH_THREADS (cores ÷
jobs at once, threads_per_job.py) from its job file; the parent shows one job-level bar.

Ctrl-C (or SIGTERM to the parent): the workers ignore SIGINT; the parent sends each worker
SIGTERM, which raises JobInterrupted inside the run (the runner records `failed:
JobInterrupted` and releases the run lock); jobs not yet started are cancelled. Every
unfinished run stays partial and resumes from its last checkpoint on the next `harness run`.
A worker that dies (killed, out of memory) breaks the pool: its unfinished jobs are retried
once in a fresh pool, then reported failed.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from harness.launch.job_file import JobFile, install_stop_handlers, run_job_file
from harness.launch.outcomes import FAILED, JobOutcome, JobProgress, LaunchInterrupted, outcome_from_folder
from harness.plugins import import_modules

LAUNCHER = "local"
STOP_GRACE_S = 20.0


def _worker_init(imports: list[str]) -> None:
    install_stop_handlers(sigint=False)
    import_modules(imports)


def _worker_run(path: str) -> dict:
    return run_job_file(path, launcher=LAUNCHER).to_dict()


def _context() -> multiprocessing.context.BaseContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["harness.runner", "harness.launch.local_pool", "torch.optim", "torch._dynamo"])
        return ctx
    return multiprocessing.get_context("spawn")


def stop_pool(executor: ProcessPoolExecutor, grace_s: float = STOP_GRACE_S) -> None:
    """Cancel what has not started, SIGTERM every worker (each interrupts its run cleanly and
    then exits), wait, then SIGKILL stragglers."""
    processes = list(getattr(executor, "_processes", {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            try:
                os.kill(process.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace_s
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
    for process in processes:
        if process.is_alive():
            process.kill()
            process.join(5)


def run_local_pool(jobs: list[tuple[Path, JobFile]], workers: int, progress: JobProgress, imports: list[str], max_attempts: int = 2) -> list[JobOutcome]:
    """Run the jobs on `workers` processes; outcomes in the order of `jobs`."""
    outcomes: dict[str, JobOutcome] = {}
    attempts = {job.spec.run_id: 0 for _, job in jobs}
    todo = list(jobs)
    while todo:
        retry: list[tuple[Path, JobFile]] = []
        executor = ProcessPoolExecutor(max_workers=max(1, min(workers, len(todo))), mp_context=_context(), initializer=_worker_init, initargs=(imports,))
        futures: dict[Future, tuple[Path, JobFile]] = {}
        try:
            for path, job in todo:
                attempts[job.spec.run_id] += 1
                futures[executor.submit(_worker_run, str(path))] = (path, job)
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                for future in finished:
                    path, job = futures[future]
                    run_id = job.spec.run_id
                    try:
                        outcome = JobOutcome.from_dict(future.result())
                    except BrokenProcessPool:
                        outcome = outcome_from_folder(job.spec, job.results, LAUNCHER)
                        if outcome.state != "done":
                            if attempts[run_id] < max_attempts:
                                retry.append((path, job))
                                continue
                            outcome = JobOutcome(run_id, FAILED, "its worker process died (killed or out of memory) twice", outcome.folder, launcher=LAUNCHER)
                    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
                        outcome = JobOutcome(run_id, FAILED, f"{type(exc).__name__}: {exc}", launcher=LAUNCHER)
                    outcome.attempts = attempts[run_id]
                    outcomes[run_id] = outcome
                    progress.add(outcome)
        except KeyboardInterrupt:
            stop_pool(executor)
            for _, job in jobs:
                if job.spec.run_id not in outcomes:
                    outcomes[job.spec.run_id] = outcome_from_folder(job.spec, job.results, LAUNCHER, "interrupted")
            raise LaunchInterrupted(_ordered(jobs, outcomes)) from None
        except BaseException:
            stop_pool(executor)
            raise
        executor.shutdown(wait=True)
        todo = retry
    return _ordered(jobs, outcomes)


def _ordered(jobs: list[tuple[Path, JobFile]], outcomes: dict[str, JobOutcome]) -> list[JobOutcome]:
    return [outcomes[job.spec.run_id] for _, job in jobs if job.spec.run_id in outcomes]
