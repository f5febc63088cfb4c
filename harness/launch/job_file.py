"""A job is a pure function of its job file: `python -m harness.launch.job_file JOB.json`.

A job file holds the RunSpec (RunSpec.to_dict) and where to run it: results folder, dataset
cache, device and the device options (determinism, sim backends, device changes on resume:
harness/protocol/device_options.py), the command that made it, extra modules to import (plugins, test tasks: harness/plugins.py) and
environment variables for the worker (HARNESS_QUIET, HARNESS_TORCH_THREADS, and the run's
HARNESS_EVAL_WORKERS and HARNESS_PROFILE, which run_job passes to run_one). Running it twice
is safe: the run folder's lock refuses a second concurrent run, a finished run is skipped and a
partial one resumes from its checkpoint, so any launcher (process pool, Slurm requeue, Ray
retry) may retry a job freely.

A job whose task stops its hardware for safety (`harness.task_api.HardwareStopped`, e.g. the real
arm's `ArmStopped`) fails with "safety stop: ..." and ends the launch in that process: no later
job starts (each returns not-started), and the device's own latch refuses later launches until
the operator acknowledges the stop.

Job files live beside the records, outside any run folder (a run that restarts from scratch
clears its own folder): `<results>/_jobs/<budget>/<task>/<method>/<variant>/seed<N>.json`.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.errors import UserError
from harness.interrupts import interrupt_behind
from harness.launch.outcomes import DONE_NOW, FAILED, INTERRUPTED, NOT_STARTED, SKIPPED, JobOutcome, outcome_from_folder
from harness.plugins import check_job_imports, import_modules
from harness.protocol.spec import RunSpec
from harness.records.atomic_files import write_json_atomic
from harness.task_api import HardwareStopped

FORMAT = "harness-job/1"
JOBS_DIR = "_jobs"


class JobInterrupted(KeyboardInterrupt):
    """Raised in a worker when its launcher stops it (SIGTERM, or SIGINT): the run stays partial."""


@dataclass
class JobFile:
    spec: RunSpec
    results: str
    data_dir: str | None = None
    device: str = "auto"
    command: str = ""
    dataset_path: str | None = None
    imports: list[str] = field(default_factory=list)
    env: dict[str, str] = field(default_factory=dict)
    options: dict[str, Any] = field(default_factory=dict)  # DeviceOptions.to_dict()

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "spec": self.spec.to_dict(),
            "results": self.results,
            "data_dir": self.data_dir,
            "device": self.device,
            "command": self.command,
            "dataset_path": self.dataset_path,
            "imports": list(self.imports),
            "env": dict(self.env),
            "options": dict(self.options),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> JobFile:
        if data.get("format") != FORMAT:
            raise UserError(f"not a harness job file (format {data.get('format')!r}, expected {FORMAT!r})")
        return cls(
            spec=RunSpec.from_dict(data["spec"]),
            results=data["results"],
            data_dir=data.get("data_dir"),
            device=data.get("device", "auto"),
            command=data.get("command", ""),
            dataset_path=data.get("dataset_path"),
            imports=list(data.get("imports") or []),
            env=checked_env({str(k): str(v) for k, v in (data.get("env") or {}).items()}, "job file"),
            options=dict(data.get("options") or {}),
        )

    @classmethod
    def read(cls, path: Path | str, allowed_imports: list[str] | None = None) -> JobFile:
        """The job in `path`, checked as untrusted data: HARNESS_* env only, and imports only
        of the modules the launching process imports (`allowed_imports`, default $HARNESS_IMPORTS)."""
        try:
            data = json.loads(Path(path).read_text())
        except FileNotFoundError:
            raise UserError(f"job file {path}: no such file") from None
        except json.JSONDecodeError as exc:
            raise UserError(f"job file {path}: not JSON ({exc})") from None
        if not isinstance(data, dict):
            raise UserError(f"job file {path}: not a JSON object")
        try:
            job = cls.from_dict(data)
        except UserError as exc:
            raise UserError(f"job file {path}: {exc}") from None
        check_job_imports(job.imports, f"job file {path}", allowed_imports)
        return job

    def path_under(self, results: Path | str) -> Path:
        return Path(results) / JOBS_DIR / f"{self.spec.run_id}.json"

    def write(self) -> Path:
        path = self.path_under(self.results)
        write_json_atomic(path, self.to_dict())
        return path


def checked_env(env: dict[str, str], source: str) -> dict[str, str]:
    """`env` if it sets only HARNESS_* variables (the worker's settings); anything else
    (LD_PRELOAD, PATH, PYTHONPATH, ...) would reach the worker and its children: UserError."""
    for name in env:
        if not name.startswith("HARNESS_"):
            raise UserError(f"environment variable {name!r} in the {source}'s env: only HARNESS_* variables are allowed (e.g. HARNESS_QUIET, HARNESS_TORCH_THREADS)")
    return env


# --- interruption: the launcher stops a worker with SIGTERM (or the user with Ctrl-C)
_stopping = False
_in_job = 0  # > 0 while a run (or a sweep trial) is in progress in this process


_safety_stop: str | None = None  # set when a job's hardware stopped for safety: later jobs do not start


def stopping() -> bool:
    return _stopping


def abort_after_safety_stop(reason: str) -> None:
    """No later job of this process starts: a task stopped its hardware for safety (`HardwareStopped`)."""
    global _safety_stop
    _safety_stop = reason


def reset_safety_stop() -> None:
    """A new launch starts (the device itself refuses until its stop is acknowledged)."""
    global _safety_stop
    _safety_stop = None


def reset_stopping() -> None:
    global _stopping
    _stopping = False


def _raise_interrupted(signum: int, frame: object) -> None:
    """The first signal interrupts the job in progress (if any); later ones are ignored so that
    the run can record its state. An idle worker just stops taking jobs."""
    global _stopping
    already = _stopping
    _stopping = True
    if not already and _in_job:
        raise JobInterrupted(f"stopped by {signal.Signals(signum).name}")


@contextmanager
def job_in_progress() -> Iterator[None]:
    """Marks a job as running: a stop signal now interrupts it (at once if one came already)."""
    global _in_job
    if _stopping:
        raise JobInterrupted("stopped before the job started")
    _in_job += 1
    try:
        yield
    finally:
        _in_job -= 1


def install_stop_handlers(sigint: bool = True) -> None:
    """SIGTERM (and SIGINT unless `sigint=False`, then ignored) raise JobInterrupted once in the main thread."""
    signal.signal(signal.SIGTERM, _raise_interrupted)
    signal.signal(signal.SIGINT, _raise_interrupted if sigint else signal.SIG_IGN)


def run_job(job: JobFile, launcher: str = "", show_progress: bool = False, apply_env: bool = True) -> JobOutcome:
    """Run one job to an outcome. Failures (the method raising, a bad dataset, ...) become a
    failed outcome with the reason; only an interruption or a SystemExit escapes as an exception."""
    from harness.protocol.device_options import DeviceOptions
    from harness.runner import run_one

    spec = job.spec
    host = socket.gethostname()
    if stopping():
        return JobOutcome(spec.run_id, NOT_STARTED, "launcher stopping", launcher=launcher, host=host, pid=os.getpid())
    if _safety_stop is not None:
        return JobOutcome(spec.run_id, NOT_STARTED, f"not started: an earlier job's safety stop ended the launch ({_safety_stop})", launcher=launcher, host=host, pid=os.getpid())
    if apply_env:
        os.environ.update(job.env)
    try:
        import_modules(job.imports)
        with job_in_progress():
            outcome = run_one(
                spec,
                Path(job.results),
                Path(job.data_dir) if job.data_dir else None,
                job.device,
                job.command,
                dataset_path=Path(job.dataset_path) if job.dataset_path else None,
                show_progress=show_progress,
                options=DeviceOptions.from_dict(job.options),
                torch_threads=int(job.env["HARNESS_TORCH_THREADS"]) if "HARNESS_TORCH_THREADS" in job.env else None,
                eval_workers=int(job.env.get("HARNESS_EVAL_WORKERS", "1")),
                profile=job.env.get("HARNESS_PROFILE") == "1",
            )
    except JobInterrupted as exc:
        return outcome_from_folder(spec, job.results, launcher, f"interrupted ({exc})")
    except HardwareStopped as exc:
        abort_after_safety_stop(str(exc))
        return JobOutcome(spec.run_id, FAILED, f"safety stop: {exc}", launcher=launcher, host=host, pid=os.getpid())
    except UserError as exc:
        if "being run by another process" in str(exc):
            return JobOutcome(spec.run_id, SKIPPED, "being run by another process right now", launcher=launcher, host=host, pid=os.getpid())
        return JobOutcome(spec.run_id, FAILED, str(exc), launcher=launcher, host=host, pid=os.getpid())
    except Exception as exc:  # noqa: BLE001 - a failing job must not stop the others
        stop = interrupt_behind(exc)
        if isinstance(stop, JobInterrupted):
            return outcome_from_folder(spec, job.results, launcher, f"interrupted ({stop})")
        if stop is not None:
            raise stop from None  # Ctrl-C in a one-job launch: the launcher stops, as for any Ctrl-C
        return JobOutcome(spec.run_id, FAILED, f"{type(exc).__name__}: {exc}", launcher=launcher, host=host, pid=os.getpid())
    summary = outcome.summary or {}
    state = DONE_NOW if outcome.state == "done" else SKIPPED
    reason = outcome.reason if state == SKIPPED else ""
    return JobOutcome(spec.run_id, state, reason, str(outcome.folder), summary.get("final_success_once"), summary.get("wall_s"), host, os.getpid(), launcher, device=outcome.device)


def run_job_file(path: Path | str, launcher: str = "", allowed_imports: list[str] | None = None) -> JobOutcome:
    """`allowed_imports`: the modules the launcher imports (handed over in memory); default this
    process's $HARNESS_IMPORTS, which a worker inherits from the process that started it."""
    return run_job(JobFile.read(path, allowed_imports), launcher)


def main(argv: list[str] | None = None) -> int:
    """`python -m harness.launch.job_file JOB.json [JOB.json ...]`: run the jobs in order, print
    one JSON outcome per line; exit 0 if none failed, 1 if some failed, 130 if interrupted."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(main.__doc__)
        return 0 if args else 2
    install_stop_handlers()
    code = 0
    for path in args:
        try:
            outcome = run_job_file(path, launcher="job_file")
        except UserError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print(json.dumps(outcome.to_dict()), flush=True)
        if outcome.state == FAILED:
            code = 1
        if outcome.state in (INTERRUPTED, NOT_STARTED):
            return 130
    return code


if __name__ == "__main__":
    raise SystemExit(main())
