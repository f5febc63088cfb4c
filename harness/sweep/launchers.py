"""Where sweep workers run: each worker is `run_worker(config)` (harness.sweep.study) claiming
slots from the shared study until none is left.

- local: `--workers N` processes `python -m harness.sweep.study worker_config.json`
  (logs in <results>/sweeps/<study>/worker<i>.log). Ctrl-C: each worker gets SIGINT (the
  terminal's process group) or SIGTERM from the parent, puts its trial's slot back and exits.
- slurm: a submitit array of N tasks (options as for `harness run --launcher slurm`); on
  preemption a task puts its slot back and is requeued (submitit checkpoint). The storage must
  be reachable from the nodes: PostgreSQL, or a journal file on a shared filesystem.
- ray: N Ray tasks (`--ray-address` / $RAY_ADDRESS, else a local instance).

The parent only watches the study (a progress bar over finished trials / cap) and waits.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from harness.launch.outcomes import JobProgress
from harness.plugins import default_imports
from harness.sweep.study import FINISHED_STATES, PARENT_PID_ENV, SweepConfig, open_storage

STOP_GRACE_S = 30.0


class SweepInterrupted(KeyboardInterrupt):
    pass


def _finished(config: SweepConfig, storage: Any) -> tuple[int, int]:
    import optuna

    try:
        study = optuna.load_study(study_name=config.study, storage=storage)
        trials = study.get_trials(deepcopy=False)
    except Exception:  # noqa: BLE001 - a transient storage error: report nothing new
        return -1, -1
    finished = sum(1 for t in trials if t.state in FINISHED_STATES)
    failed = sum(1 for t in trials if t.state.name == "FAIL")
    return finished, failed


class StudyWatcher:
    def __init__(self, config: SweepConfig, progress: JobProgress, already: int) -> None:
        self.config = config
        self.progress = progress
        self.storage = open_storage(config.storage, config.heartbeat_s)
        self.seen = already
        self.fails_at_start = _finished(config, self.storage)[1]

    def poll(self) -> None:
        finished, failed = _finished(self.config, self.storage)
        if finished < 0:
            return
        self.progress.advance(max(0, finished - self.seen))
        self.seen = max(self.seen, finished)
        new_fails = max(0, failed - self.fails_at_start)
        self.progress.note(f"{finished}/{self.config.cap} trials finished" + (f", {new_fails} failed" if new_fails else ""))


def run_in_process(config: SweepConfig, watcher: StudyWatcher) -> None:
    """One local worker, in this process (no start-up cost); Ctrl-C puts its trial back."""
    from harness.sweep.study import run_worker

    saved = dict(os.environ)
    try:
        done = run_worker(config, 0, handle_signals=True, on_trial_done=watcher.poll)
    finally:
        os.environ.clear()
        os.environ.update(saved)
    watcher.poll()
    if done.get("interrupted") or done.get("stopped"):
        raise SweepInterrupted()


def worker_pythonpath(existing: str) -> str:
    """This process's own import roots (e.g. a checkout, a tests folder), not the interpreter's."""
    prefixes = tuple({sys.prefix, sys.base_prefix, sys.exec_prefix})
    own = [p for p in sys.path if p and "site-packages" not in p and not p.startswith(prefixes) and Path(p).is_dir()]
    own = [str(Path(p).resolve()) for p in own] + ([existing] if existing else [])
    return os.pathsep.join(dict.fromkeys(own))


def run_local_workers(config_path: Path, config: SweepConfig, workers: int, watcher: StudyWatcher) -> list[int]:
    env = dict(os.environ) | config.env
    # the workers read the config from disk: the modules it may name are this process's own
    env["HARNESS_IMPORTS"] = ",".join(dict.fromkeys(default_imports() + list(config.imports)))
    env["PYTHONPATH"] = worker_pythonpath(env.get("PYTHONPATH", ""))
    env[PARENT_PID_ENV] = str(os.getpid())  # each worker dies with this process (no orphans after kill -9)
    procs: list[subprocess.Popen] = []
    logs = []
    for index in range(workers):
        log = (config.out_dir / f"worker{index}.log").open("a")
        logs.append(log)
        procs.append(subprocess.Popen([sys.executable, "-m", "harness.sweep.study", str(config_path), "--worker-index", str(index)], stdout=log, stderr=subprocess.STDOUT, env=env))
    try:
        while any(p.poll() is None for p in procs):
            watcher.poll()
            time.sleep(0.5)
        watcher.poll()
    except KeyboardInterrupt:
        stop_processes(procs)
        raise SweepInterrupted() from None
    finally:
        for log in logs:
            log.close()
    return [p.returncode for p in procs]


def stop_processes(procs: list[subprocess.Popen], grace_s: float = STOP_GRACE_S) -> None:
    for p in procs:
        if p.poll() is None:
            try:
                p.send_signal(signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace_s
    for p in procs:
        try:
            p.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)


try:
    from submitit.helpers import Checkpointable as _Checkpointable
except ImportError:
    _Checkpointable = object  # type: ignore[assignment,misc]


class SlurmSweepWorker(_Checkpointable):  # type: ignore[misc,valid-type]
    """One array task = one sweep worker; on preemption it puts its slot back and is requeued.
    `imports`: the submitting process's modules, the only ones the config file may name."""

    def __init__(self, imports: list[str] | None = None) -> None:
        self.imports = None if imports is None else list(imports)

    def __call__(self, config_path: str, worker_index: int) -> dict[str, int]:
        from harness.sweep.study import run_worker

        return run_worker(SweepConfig.read(config_path, self.imports), worker_index, handle_signals=False)

    def checkpoint(self, config_path: str, worker_index: int) -> Any:
        from submitit.helpers import DelayedSubmission

        from harness.sweep.study import release_current

        release_current("preempted or timed out on Slurm; requeued")
        return DelayedSubmission(self, config_path, worker_index)


def run_slurm_workers(config_path: Path, config: SweepConfig, workers: int, options: Any, watcher: StudyWatcher) -> list[int]:
    from harness.launch.slurm import make_executor

    folder = Path(options.folder) if options.folder else config.out_dir / "slurm"
    executor = make_executor(options, folder / "%j", workers)
    jobs = executor.map_array(SlurmSweepWorker(list(config.imports)), [str(config_path.resolve())] * workers, list(range(workers)))
    ids = sorted({j.job_id.split("_")[0] for j in jobs})
    watcher.progress.note(f"submitted {workers} worker(s) as Slurm job {', '.join(ids)}")
    try:
        while not all(j.done() for j in jobs):
            watcher.poll()
            time.sleep(options.poll_s)
        watcher.poll()
    except KeyboardInterrupt:
        raise SweepInterrupted(f"stopped watching: Slurm job(s) {', '.join(ids)} keep running (scancel {' '.join(ids)} stops them)") from None
    codes = []
    for j in jobs:
        try:
            j.result()
            codes.append(0)
        except Exception:  # noqa: BLE001
            codes.append(1)
    return codes


def _ray_worker(config_dict: dict[str, Any], worker_index: int) -> dict[str, int]:
    from harness.sweep.study import run_worker

    return run_worker(SweepConfig.from_dict(config_dict), worker_index, handle_signals=False)


def run_ray_workers(config: SweepConfig, workers: int, address: str | None, cpus_per_worker: float, watcher: StudyWatcher) -> list[int]:
    import ray

    from harness.launch.ray_launcher import connect

    started = connect(address, workers)
    try:
        remote = ray.remote(num_cpus=cpus_per_worker, max_retries=1, retry_exceptions=False)(_ray_worker)
        refs = [remote.remote(config.to_dict(), i) for i in range(workers)]
        pending = list(refs)
        codes = []
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in ready:
                    try:
                        ray.get(ref)
                        codes.append(0)
                    except Exception:  # noqa: BLE001
                        codes.append(1)
                watcher.poll()
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref)  # KeyboardInterrupt inside the task: it puts its slot back
            ray.wait(pending, num_returns=len(pending), timeout=STOP_GRACE_S)
            raise SweepInterrupted() from None
        return codes
    finally:
        if started:
            ray.shutdown()
