"""The `ray` launcher: one Ray core task per job.

`--ray-address ADDR` (or $RAY_ADDRESS) connects to a running cluster (`auto` on a cluster
node, `ray://head:10001` through Ray Client); with neither, a local Ray instance sized to
`--workers` CPUs is started for this command and shut down after it. Each task asks for
`cpus_per_job` CPUs and `gpus_per_job` GPUs (`@ray.remote(num_cpus=..., num_gpus=...)`) and runs the job's content (the same dict
as its job file, so nodes need not read the submitting machine's files, only write the shared
results folder); at most `--workers` tasks are in flight. A task whose worker process dies is
retried once by Ray (`max_retries=1`), which is safe: the run folder's lock and resume make
a job idempotent. Ctrl-C cancels the in-flight tasks (their runs stay partial and resumable).

GPUs (`--ray-gpus`): Ray gives a task the GPUs it reserved (it sets CUDA_VISIBLE_DEVICES) and
hides the others, so a task that reserves none runs on the CPU even on a GPU node. Default:
1 GPU per job for `--device cuda`, and for `--device auto` when the cluster has GPUs
(`ray.cluster_resources()`), else 0. A fraction (`--ray-gpus 0.25`) packs several small runs
(a quick-budget DT uses well under a GPU) onto one GPU; above 1 it must be a whole number (Ray's
rule). `--device cuda` on a cluster without GPUs, or `--ray-gpus` > 0 with `--device cpu`,
is a one-line error. Each outcome's `extra["ray_resources"]` says what the task was given.

On a cluster: `harness` must be importable on every node (install it there, or pass a
runtime_env), and the results folder must be on a filesystem every node shares.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from harness.errors import UserError
from harness.launch.job_file import JobFile, run_job
from harness.launch.outcomes import FAILED, JobOutcome, JobProgress, LaunchInterrupted, outcome_from_folder

LAUNCHER = "ray"
LOCAL_OBJECT_STORE_BYTES = 100 * 1024 * 1024


def _ray_job(job_dict: dict[str, Any]) -> dict[str, Any]:
    import ray

    outcome = run_job(JobFile.from_dict(job_dict), launcher=LAUNCHER)
    outcome.extra["ray_resources"] = dict(ray.get_runtime_context().get_assigned_resources())
    return outcome.to_dict()


def check_ray_gpus(gpus_per_job: float | None, device: str) -> None:
    """The one-line errors a `--ray-gpus` value can cause, before Ray is started."""
    if gpus_per_job is None:
        return
    if gpus_per_job < 0:
        raise UserError(f"--ray-gpus {gpus_per_job}: must be >= 0")
    if gpus_per_job > 1 and gpus_per_job != int(gpus_per_job):
        raise UserError(f"--ray-gpus {gpus_per_job}: above 1 it must be a whole number (Ray's rule; e.g. 0.25, 1 or 2)")
    if gpus_per_job > 0 and device == "cpu":
        raise UserError(f"--ray-gpus {gpus_per_job} with --device cpu: a CPU run needs no GPU (valid: --device auto or cuda, or --ray-gpus 0)")


def ray_gpus_for(device: str, gpus_per_job: float | None, cluster_gpus: float) -> float:
    """GPUs each task reserves (see the module docstring); UserError when none can be had."""
    check_ray_gpus(gpus_per_job, device)
    wanted = gpus_per_job if gpus_per_job is not None else (1.0 if device == "cuda" or (device == "auto" and cluster_gpus > 0) else 0.0)
    if wanted > 0 and cluster_gpus <= 0:
        raise UserError(f"--launcher ray{' --device cuda' if device == 'cuda' else ''}: the Ray cluster has no GPUs (ray.cluster_resources() lists none; valid: --device cpu or auto)")
    return float(wanted)


def remote_options(cpus_per_job: float, gpus_per_job: float) -> dict[str, Any]:
    """The options of each job's `ray.remote` task."""
    return {"num_cpus": cpus_per_job, "num_gpus": gpus_per_job, "max_retries": 1, "retry_exceptions": False}


def connect(address: str | None, workers: int | None) -> bool:
    """Connect to (or start) Ray; True when this call started it (and should shut it down)."""
    try:
        import ray
    except ImportError:
        raise UserError("--launcher ray needs ray: pip install 'ray[default]'") from None
    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS") or None
    try:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False, object_store_memory=LOCAL_OBJECT_STORE_BYTES, log_to_driver=False)
    except ConnectionError as exc:
        raise UserError(f"--ray-address {address}: cannot connect ({exc})") from None
    return True


def run_ray(
    jobs: list[tuple[Path, JobFile]], address: str | None, workers: int | None, cpus_per_job: float, progress: JobProgress, gpus_per_job: float | None = None, device: str = "auto"
) -> list[JobOutcome]:
    import ray

    check_ray_gpus(gpus_per_job, device)
    started = connect(address, workers)
    try:
        gpus = ray_gpus_for(device, gpus_per_job, float(ray.cluster_resources().get("GPU", 0)))
        remote = ray.remote(**remote_options(cpus_per_job, gpus))(_ray_job)
        limit = workers or len(jobs)
        queue = list(enumerate(jobs))
        in_flight: dict[Any, int] = {}
        outcomes: dict[int, JobOutcome] = {}
        try:
            while queue or in_flight:
                while queue and len(in_flight) < limit:
                    index, (_, job) = queue.pop(0)
                    in_flight[remote.remote(job.to_dict())] = index
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
                for ref in ready:
                    index = in_flight.pop(ref)
                    job = jobs[index][1]
                    try:
                        outcome = JobOutcome.from_dict(ray.get(ref))
                    except Exception as exc:  # noqa: BLE001 - worker crashed twice, node lost, ...
                        outcome = outcome_from_folder(job.spec, job.results, LAUNCHER)
                        if outcome.state != "done":
                            outcome = JobOutcome(job.spec.run_id, FAILED, f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else exc}", outcome.folder, launcher=LAUNCHER)
                    outcomes[index] = outcome
                    progress.add(outcome)
        except KeyboardInterrupt:
            # a plain cancel raises KeyboardInterrupt inside the task (the run records it and
            # releases its lock); tasks still there after the grace period are killed
            for ref in in_flight:
                ray.cancel(ref)
            deadline = time.monotonic() + 10
            while in_flight and time.monotonic() < deadline:
                ready, _ = ray.wait(list(in_flight), num_returns=len(in_flight), timeout=1.0)
                for ref in ready:
                    in_flight.pop(ref, None)
            for ref in in_flight:
                ray.cancel(ref, force=True)
            for index, (_, job) in enumerate(jobs):
                if index not in outcomes:
                    outcomes[index] = outcome_from_folder(job.spec, job.results, LAUNCHER, "cancelled")
            raise LaunchInterrupted([outcomes[i] for i in range(len(jobs))]) from None
        return [outcomes[i] for i in range(len(jobs))]
    finally:
        if started:
            ray.shutdown()
