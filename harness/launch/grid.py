"""`launch_jobs`: every spec of a grid becomes a job file (or is skipped: done, or running elsewhere),
the pending jobs run on one launcher, and each ends as one JobOutcome."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console

from harness.errors import UserError, unknown_choice
from harness.launch.eval_workers import cores_per_job, eval_workers_per_job
from harness.launch.job_file import JobFile, reset_safety_stop, run_job
from harness.launch.outcomes import (
    INTERRUPTED,
    SKIPPED,
    JobOutcome,
    LaunchInterrupted,
    job_progress,
    outcome_from_folder,
    outcomes_table,
    resumable_table,
)
from harness.launch.slurm import SlurmOptions, check_slurm_device
from harness.launch.threads_per_job import available_cores, threads_per_job
from harness.plugins import default_imports
from harness.protocol.device_options import DEVICES, DeviceOptions
from harness.protocol.spec import RunSpec
from harness.records.device_segments import recorded_segments
from harness.records.store import DONE, RUNNING, RunStore

LAUNCHERS = ("local", "slurm", "ray")


def default_workers() -> int:
    return available_cores()


def check_launcher(launcher: str, workers: int | None) -> None:
    if launcher not in LAUNCHERS:
        raise unknown_choice("launcher", launcher, LAUNCHERS)
    if workers is not None and workers < 1:
        raise UserError(f"--workers {workers}: must be >= 1")


@contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While launching, SIGTERM to the parent stops it like Ctrl-C (workers stop cleanly)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt("SIGTERM")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def launch_jobs(
    specs: list[RunSpec],
    launcher: str = "local",
    workers: int | None = None,
    results: Path | str = "results",
    data_dir: Path | str | None = None,
    device: str = "auto",
    *,
    command: str = "",
    dataset_path: Path | str | None = None,
    imports: list[str] | None = None,
    slurm: SlurmOptions | None = None,
    ray_address: str | None = None,
    ray_cpus_per_job: float = 1.0,
    ray_gpus_per_job: float | None = None,
    options: DeviceOptions | None = None,
    threads: int | None = None,
    console: Console | None = None,
    show_progress: bool = True,
    eval_workers: int | None = 1,
    eval_oversubscribe: bool = False,
    profile: bool = False,
) -> list[JobOutcome]:
    """Run every spec as one run folder; return one outcome per spec, in order.

    Raises LaunchInterrupted (a KeyboardInterrupt carrying the outcomes so far) on Ctrl-C,
    after printing which runs are resumable when `console` is given.

    `eval_workers`: evaluation subprocesses per job (None: auto, the job's share of the cores;
    see eval_workers.py); `profile`: each run writes profile.json.

    `imports`: modules every worker imports first (plugins registering methods/tasks; default
    $HARNESS_IMPORTS). `options`: determinism, sim backends, device changes on resume
    (harness/protocol/device_options.py); `threads`: torch threads per job (default: derived, see
    threads_per_job.py); `ray_gpus_per_job`: GPUs (or a fraction) Ray reserves per job (default:
    1 for --device cuda, and for auto on a cluster with GPUs). A script calling this with the local launcher needs the usual
    `if __name__ == "__main__":` guard: pool workers start by re-importing the main module.
    """
    check_launcher(launcher, workers)
    if launcher == "local":
        from harness.runner import resolve_device

        resolve_device(device)  # one-line error for --device cuda without CUDA, before anything runs
    elif device not in DEVICES:
        raise UserError(f"unknown device {device!r} (valid: {', '.join(DEVICES)})")
    options = options or DeviceOptions()
    options.check()
    if launcher == "slurm":
        check_slurm_device(slurm or SlurmOptions(), device)
    results = Path(results).resolve()
    imports = default_imports() if imports is None else list(imports)
    n_threads = job_threads(specs, results, launcher, workers, slurm, ray_cpus_per_job, threads)
    job_env = {"HARNESS_QUIET": "1", "HARNESS_TORCH_THREADS": str(n_threads)}
    job_env |= _eval_env(specs, launcher, workers, results, slurm, ray_cpus_per_job, eval_workers, eval_oversubscribe, console)
    if profile:
        job_env["HARNESS_PROFILE"] = "1"
    outcomes, pending = _job_files(specs, launcher, results, data_dir, device, command, dataset_path, imports, job_env, options)
    reset_safety_stop()
    try:
        with sigterm_as_interrupt():
            for outcome in _run_pending(pending, len(specs), launcher, workers, results, imports, slurm, ray_address, (ray_cpus_per_job, ray_gpus_per_job, device), show_progress):
                outcomes[outcome.run_id] = outcome
    except LaunchInterrupted as stop:
        for outcome in stop.outcomes:
            outcomes[outcome.run_id] = outcome
        ordered = [outcomes[s.run_id] for s in specs if s.run_id in outcomes]
        if console is not None:
            console.print(outcomes_table(ordered, width=console.width))
            console.print(resumable_table(ordered))
            if stop.message != "interrupted":
                console.print(stop.message)
        raise LaunchInterrupted(ordered, stop.message) from None
    return [outcomes[s.run_id] for s in specs]


def jobs_to_run(specs: list[RunSpec], results: Path | str) -> int:
    """How many of `specs` this launch will start (neither done nor running elsewhere)."""
    store = RunStore(results)
    return sum(1 for spec in specs if store.folder(spec).state() not in (DONE, RUNNING))


def job_threads(specs: list[RunSpec], results: Path | str, launcher: str, workers: int | None, slurm: SlurmOptions | None, ray_cpus_per_job: float, requested: int | None) -> int:
    """Torch threads each job of this launch gets (threads_per_job.py), from the jobs left to run."""
    todo = jobs_to_run(specs, results)
    return threads_per_job(launcher, todo, workers, slurm_cpus=(slurm or SlurmOptions()).cpus_per_task, ray_cpus=ray_cpus_per_job, requested=requested)


def _eval_env(
    specs: list[RunSpec],
    launcher: str,
    workers: int | None,
    results: Path,
    slurm: SlurmOptions | None,
    ray_cpus_per_job: float,
    eval_workers: int | None,
    oversubscribe: bool,
    console: Console | None,
) -> dict[str, str]:
    """HARNESS_EVAL_WORKERS for every job: eval workers × concurrent jobs ≤ cores unless told otherwise."""
    todo = jobs_to_run(specs, results)
    concurrent = 1 if launcher == "local" and todo <= 1 else min(workers or default_workers(), max(todo, 1))
    share = cores_per_job(launcher, default_workers(), concurrent, (slurm or SlurmOptions()).cpus_per_task, ray_cpus_per_job)
    n, note = eval_workers_per_job(eval_workers, share, oversubscribe)
    if note and console is not None:
        console.print(note, soft_wrap=True, highlight=False, markup=False)
    return {"HARNESS_EVAL_WORKERS": str(n)}


def _job_files(
    specs: list[RunSpec],
    launcher: str,
    results: Path,
    data_dir: Path | str | None,
    device: str,
    command: str,
    dataset_path: Path | str | None,
    imports: list[str],
    env: dict[str, str],
    options: DeviceOptions,
) -> tuple[dict[str, JobOutcome], list[tuple[Path, JobFile]]]:
    """Outcomes of the specs that are done or running elsewhere (skipped), and a written job file for each other spec."""
    store = RunStore(results)
    outcomes: dict[str, JobOutcome] = {}
    pending: list[tuple[Path, JobFile]] = []
    for spec in specs:
        folder = store.folder(spec)
        state = folder.state()
        if state == DONE:
            summary = folder.read_json(folder.summary_file) or {}
            segments = recorded_segments(folder)
            device_done = str(segments[-1].get("device", "")) if segments else ""
            outcomes[spec.run_id] = JobOutcome(spec.run_id, SKIPPED, "already done", str(folder.path), summary.get("final_success_once"), summary.get("wall_s"), launcher=launcher, device=device_done)
            continue
        if state == RUNNING:
            pid = folder.status().get("pid")
            outcomes[spec.run_id] = JobOutcome(spec.run_id, SKIPPED, f"being run by another process right now (pid {pid})", str(folder.path), launcher=launcher)
            continue
        job = JobFile(
            spec=spec,
            results=str(results),
            data_dir=str(Path(data_dir).resolve()) if data_dir else None,
            device=device,
            command=command,
            dataset_path=str(Path(dataset_path).resolve()) if dataset_path else None,
            imports=imports,
            env=env,
            options=options.to_dict(),
        )
        pending.append((job.write(), job))
    return outcomes, pending


def _run_pending(
    pending: list[tuple[Path, JobFile]],
    n_specs: int,
    launcher: str,
    workers: int | None,
    results: Path,
    imports: list[str],
    slurm: SlurmOptions | None,
    ray_address: str | None,
    ray_resources: tuple[float, float | None, str],
    show_progress: bool,
) -> list[JobOutcome]:
    """Run the pending jobs on `launcher`; one job on the local launcher runs in this process."""
    if not pending:
        return []
    if launcher == "local" and len(pending) == 1:
        # one job: run it here, with its own progress bars (no pool, no worker start-up)
        _, job = pending[0]
        try:
            outcome = run_job(job, launcher="local", show_progress=show_progress, apply_env=False)
        except KeyboardInterrupt:
            raise LaunchInterrupted([outcome_from_folder(job.spec, results, "local", "interrupted")]) from None
        if outcome.state == INTERRUPTED:
            raise LaunchInterrupted([outcome])
        return [outcome]
    label = f"{len(pending)} job(s) on {launcher}" + (f" ({n_specs - len(pending)} already done/running)" if len(pending) < n_specs else "")
    with job_progress(len(pending), label, visible=show_progress) as progress:
        if launcher == "local":
            from harness.launch.local_pool import run_local_pool

            return run_local_pool(pending, workers or default_workers(), progress, imports)
        if launcher == "slurm":
            from harness.launch.slurm import run_slurm

            return run_slurm(pending, slurm or SlurmOptions(), workers, progress, results)
        from harness.launch.ray_launcher import run_ray

        cpus, gpus, device = ray_resources
        return run_ray(pending, ray_address, workers, cpus, progress, gpus_per_job=gpus, device=device)
