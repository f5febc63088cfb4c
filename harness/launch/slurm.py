"""The `slurm` launcher: a submitit job array, one array task per job file.

Options come from a profile `launchers/slurm_<name>.yaml` (or any YAML path) and/or the
command line (which wins): partition, timeout_min, cpus_per_task, mem_gb, gpus_per_node,
gres (a generic resource string, e.g. `gpu:a100:1`, for clusters that want `--gres` rather than
`--gpus-per-node`), account, qos, constraint, setup (shell lines run before each task, e.g. `module load ...`,
`source .venv/bin/activate`), additional (any other sbatch option), max_requeues, folder
(submitit's logs and pickles; default <results>/_launch/slurm) and cluster (`slurm`; `local`
runs the same array as local processes through submitit's local backend, for testing; `debug`
runs in-process). `--workers N` is the array's parallelism (`%N`).
`--device cuda` with a profile that requests no GPU (neither gpus_per_node nor gres, nor a
gres/gpus key under `additional`) is a one-line error: the task would land on a node without one.
Slurm allocates whole GPUs; `cpus_per_task` is also each job's torch threads.

Preemption and timeouts: each task is a `submitit.helpers.Checkpointable`; on the USR2 signal
Slurm sends before preempting or timing out a task, submitit calls `checkpoint()`, which
resubmits the same job file, and requeues the task. The requeued task re-runs the job file,
which resumes the run from the harness's own last checkpoint (runs checkpoint every
$HARNESS_CHECKPOINT_EVERY_S seconds, 60 by default): at most that much work is lost.

The results folder (and the dataset cache) must be on a filesystem the compute nodes share
with the submitting machine; `harness` must be installed in the environment the tasks use.
Ctrl-C in the submitting process stops watching, not the jobs: they keep running; rerun the
same command later to collect (finished runs are skipped), or `scancel` the printed job id.
"""

from __future__ import annotations

import shutil
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from harness.errors import UserError
from harness.launch.config_files import find_config_file
from harness.launch.job_file import JobFile, run_job_file
from harness.launch.outcomes import FAILED, JobOutcome, JobProgress, LaunchInterrupted, outcome_from_folder

LAUNCHER = "slurm"
CLUSTERS = ("slurm", "local", "debug")


@dataclass
class SlurmOptions:
    partition: str | None = None
    timeout_min: int = 60
    cpus_per_task: int = 1
    mem_gb: float | None = 4.0
    gpus_per_node: int = 0
    gres: str | None = None
    account: str | None = None
    qos: str | None = None
    constraint: str | None = None
    setup: list[str] = field(default_factory=list)
    additional: dict[str, Any] = field(default_factory=dict)
    max_requeues: int = 3
    folder: str | None = None
    cluster: str = "slurm"
    job_name: str = "harness"
    poll_s: float = 5.0

    @classmethod
    def load(cls, profile: str | Path | None = None, **overrides: Any) -> SlurmOptions:
        """A profile (name -> launchers/slurm_<name>.yaml, or a path) with `overrides` (None = unset) on top."""
        values: dict[str, Any] = {}
        if profile:
            path = find_config_file(str(profile), "launchers", "slurm_{}.yaml", "--slurm-profile")
            raw = yaml.safe_load(path.read_text()) or {}
            if not isinstance(raw, dict):
                raise UserError(f"Slurm profile {path}: expected a mapping of options")
            values.update(raw)
        values.update({k: v for k, v in overrides.items() if v is not None})
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise UserError(f"Slurm options: unknown key(s) {unknown} (valid: {', '.join(sorted(known))})")
        values["setup"] = values.get("setup") or []
        values["additional"] = values.get("additional") or {}
        options = cls(**values)
        if options.cluster not in CLUSTERS:
            raise UserError(f"Slurm option cluster={options.cluster!r} (valid: {', '.join(CLUSTERS)})")
        for key in ("timeout_min", "cpus_per_task"):
            if int(getattr(options, key)) < 1:
                raise UserError(f"Slurm option {key}={getattr(options, key)!r}: must be >= 1")
        if isinstance(options.setup, str):
            options.setup = [options.setup]
        return options

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


try:
    from submitit.helpers import Checkpointable as _Checkpointable
except ImportError:  # submitit is only needed for --launcher slurm
    _Checkpointable = object  # type: ignore[assignment,misc]


class SlurmJob(_Checkpointable):  # type: ignore[misc,valid-type]
    """One array task: runs a job file. On preemption/timeout, resubmits itself (same file).
    `imports`: the modules the submitting process imports, the only ones a job file may name
    (default: the task's $HARNESS_IMPORTS, which Slurm exports from the submitting shell)."""

    def __init__(self, imports: list[str] | None = None) -> None:
        self.imports = None if imports is None else list(imports)

    def __call__(self, job_file: str) -> dict[str, Any]:
        return run_job_file(job_file, launcher=LAUNCHER, allowed_imports=self.imports).to_dict()

    def checkpoint(self, job_file: str) -> Any:
        from submitit.helpers import DelayedSubmission

        try:
            job = JobFile.read(job_file, self.imports)
            from harness.records.store import RunStore

            folder = RunStore(job.results).folder(job.spec)
            if folder.path.exists():
                with folder.log_file.open("a") as handle:
                    handle.write(f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} preempted or timed out: requeued; resumes from the last checkpoint\n")
        except Exception:  # noqa: BLE001 - never block the requeue
            pass
        return DelayedSubmission(self, job_file)


def make_executor(options: SlurmOptions, folder: Path, array_parallelism: int | None, threads_env: bool = True) -> Any:
    try:
        import submitit
    except ImportError:
        raise UserError("--launcher slurm needs submitit: pip install submitit") from None
    if options.cluster == "slurm" and shutil.which("sbatch") is None:
        raise UserError("--launcher slurm: no `sbatch` on this machine (run on a Slurm login node, or set cluster: local in the profile to try it locally)")
    executor = submitit.AutoExecutor(folder=str(folder), cluster=options.cluster, slurm_max_num_timeout=options.max_requeues, local_max_num_timeout=options.max_requeues)
    params: dict[str, Any] = {
        "name": options.job_name,
        "timeout_min": int(options.timeout_min),
        "cpus_per_task": int(options.cpus_per_task),
        "slurm_setup": list(options.setup),
    }
    if options.mem_gb is not None:
        params["mem_gb"] = float(options.mem_gb)
    if options.gpus_per_node:
        params["gpus_per_node"] = int(options.gpus_per_node)
    if options.gres:
        params["slurm_gres"] = str(options.gres)
    if options.partition:
        params["slurm_partition"] = options.partition
    if array_parallelism:
        params["slurm_array_parallelism"] = int(array_parallelism)
    additional = dict(options.additional)
    for key in ("account", "qos", "constraint"):
        if getattr(options, key):
            additional[key] = getattr(options, key)
    if additional:
        params["slurm_additional_parameters"] = additional
    executor.update_parameters(**params)
    return executor


def requests_gpu(options: SlurmOptions) -> bool:
    return bool(options.gpus_per_node) or bool(options.gres) or any(k in options.additional for k in ("gres", "gpus", "gpus_per_node", "gpus-per-node"))


def check_slurm_device(options: SlurmOptions, device: str) -> None:
    if device == "cuda" and not requests_gpu(options):
        raise UserError("--device cuda with --launcher slurm: the Slurm profile requests no GPU (set gpus_per_node: 1 or gres: gpu:1 in it, or pass --slurm-gpus 1; launchers/README.md)")


def _failure_reason(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).strip().splitlines() if line.strip()]
    # submitit puts the remote traceback in the message: keep its last line (the error itself)
    return f"{type(exc).__name__}: {lines[-1] if lines else exc}"


def run_slurm(jobs: list[tuple[Path, JobFile]], options: SlurmOptions, workers: int | None, progress: JobProgress, results: Path) -> list[JobOutcome]:
    folder = Path(options.folder) if options.folder else Path(results) / "_launch" / "slurm"
    executor = make_executor(options, folder / "%j", workers)
    imports = sorted({name for _, job in jobs for name in job.imports})  # this process's own JobFiles
    submitted = executor.map_array(SlurmJob(imports), [str(path.resolve()) for path, _ in jobs])
    ids = sorted({job.job_id.split("_")[0] for job in submitted})
    progress.note(f"submitted {len(submitted)} task(s) as job {', '.join(ids)}")
    outcomes: dict[int, JobOutcome] = {}
    try:
        while len(outcomes) < len(submitted):
            for index, sjob in enumerate(submitted):
                if index in outcomes or not sjob.done():
                    continue
                _, job = jobs[index]
                try:
                    outcome = JobOutcome.from_dict(sjob.result())
                except Exception as exc:  # noqa: BLE001 - the task failed outside run_job (node failure, timeout, ...)
                    outcome = outcome_from_folder(job.spec, job.results, LAUNCHER)
                    if outcome.state != "done":
                        outcome = JobOutcome(job.spec.run_id, FAILED, _failure_reason(exc), outcome.folder, launcher=LAUNCHER)
                outcome.extra["slurm_job_id"] = sjob.job_id
                outcomes[index] = outcome
                progress.add(outcome)
            if len(outcomes) < len(submitted):
                time.sleep(options.poll_s)
    except KeyboardInterrupt:
        rest = []
        for index, (_, job) in enumerate(jobs):
            if index not in outcomes:
                outcomes[index] = outcome_from_folder(job.spec, job.results, LAUNCHER, f"still queued/running as Slurm job {submitted[index].job_id}")
            rest.append(outcomes[index])
        raise LaunchInterrupted(rest, f"stopped watching: the Slurm job(s) {', '.join(ids)} keep running (scancel {' '.join(ids)} stops them)") from None
    return [outcomes[i] for i in range(len(jobs))]
