"""Torch threads per job: a launcher setting (`--threads-per-job N`), by default derived from the
cores a job gets, so a 16-core node running 4 jobs gives each 4 threads (the E²DT refresh's
embedding and k-DPP kernel build are torch operations and use them) and a 2-core machine
running 2 jobs gives each 1 (small models on shared cores: one thread each is fastest).

- local: cores of this process (its CPU affinity) ÷ the jobs running at once
  (min(--workers, pending jobs)), at least 1;
- slurm: the profile's `cpus_per_task` (Slurm gives each task that many cores);
- ray: the CPUs Ray reserves per job (`--ray-cpus`), rounded down, at least 1.

$HARNESS_TORCH_THREADS, when set, wins over the derived value (but not over --threads-per-job).
"""

from __future__ import annotations

import os

from harness.errors import UserError


def available_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def threads_per_job(launcher: str, pending_jobs: int, workers: int | None, *, slurm_cpus: int = 1, ray_cpus: float = 1.0, requested: int | None = None, cores: int | None = None) -> int:
    if requested is not None:
        if requested < 1:
            raise UserError(f"--threads-per-job {requested}: must be >= 1")
        return int(requested)
    from_env = os.environ.get("HARNESS_TORCH_THREADS")
    if from_env:
        return max(1, int(from_env))
    if launcher == "slurm":
        return max(1, int(slurm_cpus))
    if launcher == "ray":
        return max(1, int(ray_cpus))
    cores = cores or available_cores()
    parallel = max(1, min(workers or cores, max(1, pending_jobs)))
    return max(1, cores // parallel)
