"""Optuna studies for sweeps: storage, the trial cap, workers, and resuming.

Storage: a path (default `<results>/sweeps/<study>.log`) is an Optuna JournalStorage file
(`JournalFileBackend`, safe for several processes on one machine, or on a shared filesystem);
a URL (`postgresql://user@host/db`, `mysql://...`, `sqlite:///...`) is an RDBStorage, for
workers on several machines, with Optuna's heartbeat so trials of dead workers are detected.

The trial cap holds exactly, across any number of workers and machines: a study holds at most
`cap` live trials (COMPLETE, PRUNED, RUNNING or WAITING). Before workers start, `prepare_study`
(under a study lock: fcntl for journal files, a PostgreSQL advisory lock for postgres) fails
the trials of dead workers and enqueues WAITING "slots" to fill the study up to the cap (the
one-at-a-time grid's slots carry their fixed params). A worker only ever claims a WAITING slot
(the storage's atomic WAITING -> RUNNING transition: Optuna's own queue mechanism) and never
creates a trial, so no two workers run the same slot and the study never exceeds the cap.
Each worker runs the ask/tell equivalent of `study.optimize` over the slots it claims.

Interruption: a worker stopped by SIGTERM/SIGINT (or a Slurm preemption) enqueues a
replacement slot (same fixed params) and marks its trial FAIL with user_attrs["interrupted"]
(its runs stay partial and resume). A worker killed outright (SIGKILL, node lost) leaves its
trial RUNNING; the next `harness sweep` on the study marks it FAIL (same host: its process is
gone; any host: its RDB heartbeat is older than the grace period) and enqueues a replacement.
FAIL trials never count toward the cap, so a rerun of the same command completes the study to
exactly `cap` COMPLETE/PRUNED trials. Trials that failed for real (the method raised) are
retried the same way on the next rerun, with the reason kept in user_attrs["fail_reason"].
A trial whose robot stopped for safety (`HardwareStopped`, e.g. the real arm) fails and ends its
worker: no further trial runs until the operator acknowledges the stop and reruns.

Worker entry point: `python -m harness.sweep.study WORKER_CONFIG.json [--worker-index I]`.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import re
import socket
import sys
import threading
import traceback
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from harness.errors import UserError
from harness.launch.job_file import checked_env
from harness.plugins import check_job_imports

LIVE_STATES = (TrialState.COMPLETE, TrialState.PRUNED, TrialState.RUNNING, TrialState.WAITING)
FINISHED_STATES = (TrialState.COMPLETE, TrialState.PRUNED)
ATTR = "harness_sweep"  # study user attr: what the study is (checked when it is resumed)


@dataclass
class SweepConfig:
    """Everything a sweep worker needs (written as worker_config.json; a worker is a pure
    function of it and the storage)."""

    study: str
    storage: str
    method: str
    task: str
    budget: str
    mode: str
    cap: int
    seeds: list[int]
    space_path: str
    results: str
    data_dir: str | None = None
    device: str = "auto"
    overrides: list[str] = field(default_factory=list)
    imports: list[str] = field(default_factory=list)
    env: dict[str, str] = field(default_factory=dict)
    command: str = ""
    heartbeat_s: int = 60
    launch: int = 0  # how many launches of this study came before this one (seeds its samplers)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SweepConfig:
        return cls(**{k: v for k, v in data.items() if k in cls.__dataclass_fields__})

    @property
    def out_dir(self) -> Path:
        return Path(self.results) / "sweeps" / self.study

    def write(self) -> Path:
        path = self.out_dir / "worker_config.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)  # may hold a storage password
        with os.fdopen(fd, "w") as handle:
            json.dump(self.to_dict(), handle, indent=1)
        os.replace(tmp, path)
        return path

    @classmethod
    def read(cls, path: Path | str, allowed_imports: list[str] | None = None) -> SweepConfig:
        """The worker config in `path`, checked as a job file is (harness/launch/job_file.py):
        HARNESS_* env only, imports only of the launching process's (`allowed_imports`, default
        $HARNESS_IMPORTS)."""
        config = cls.from_dict(json.loads(Path(path).read_text()))
        checked_env(config.env, f"sweep config {path}")
        check_job_imports(config.imports, f"sweep config {path}", allowed_imports)
        return config

    def space(self) -> Any:
        from harness.sweep.space import load_space

        return load_space(self.space_path, self.method, self.task, self.budget, self.overrides)


# --- storage


def is_url(storage: str) -> bool:
    return "://" in storage


def redact(text: str) -> str:
    """Hide passwords in storage URLs: `postgresql://user:secret@host` -> `user:***@host` (a
    password holding `@`: up to the URL's last `@`, so no part of it shows; the host may then hide
    too, which errs on the safe side) and `?password=secret` / `&password=` query values."""
    text = re.sub(r"(://[^:/@\s]+):\S*@", r"\1:***@", text)
    return re.sub(r"([?&](?:password|passwd|pwd)=)[^&#\s]*", r"\1***", text, flags=re.IGNORECASE)


def default_storage(results: Path | str, study: str) -> str:
    return str(Path(results) / "sweeps" / f"{study}.log")


def with_driver(url: str) -> str:
    """`postgresql://` through whichever driver is installed (SQLAlchemy 2.1 defaults to psycopg 3;
    psycopg2 is the common one); `postgres://` is accepted as an alias."""
    scheme, sep, rest = url.partition("://")
    if scheme not in ("postgresql", "postgres"):
        return url
    import importlib.util

    if importlib.util.find_spec("psycopg") is None and importlib.util.find_spec("psycopg2") is not None:
        return f"postgresql+psycopg2{sep}{rest}"
    return f"postgresql{sep}{rest}"


def open_storage(storage: str, heartbeat_s: int = 60) -> optuna.storages.BaseStorage:
    if is_url(storage):
        kwargs: dict[str, Any] = {"engine_kwargs": {"pool_pre_ping": True}}
        if not storage.startswith("sqlite"):
            kwargs.update(heartbeat_interval=heartbeat_s, grace_period=max(3 * heartbeat_s, heartbeat_s + 10))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(with_driver(storage), **kwargs)
        except Exception as exc:  # noqa: BLE001 - driver missing, server down, bad credentials
            raise UserError(f"--storage {redact(storage)}: cannot open ({type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else exc})") from None
    path = Path(storage.removeprefix("journal:"))
    path.parent.mkdir(parents=True, exist_ok=True)
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str(path)))


@contextmanager
def study_lock(storage_url: str, storage: optuna.storages.BaseStorage, study: str) -> Iterator[None]:
    """Serialises `prepare_study` between launches of the same study."""
    key = int.from_bytes(hashlib.sha256(f"harness-sweep:{study}".encode()).digest()[:8], "big", signed=True)
    if is_url(storage_url) and storage_url.startswith("postgres"):
        from sqlalchemy import text

        engine = storage.engine  # type: ignore[attr-defined]
        with engine.connect() as conn:
            conn.execute(text("SELECT pg_advisory_lock(:k)"), {"k": key})
            try:
                yield
            finally:
                conn.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": key})
        return
    if is_url(storage_url):
        lock_path = Path.home() / ".cache" / "harness" / f"sweep-{key & 0xFFFFFFFF:08x}.lock"
    else:
        lock_path = Path(storage_url.removeprefix("journal:") + ".prepare-lock")  # not `.lock`: Optuna's own
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with lock_path.open("a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


# --- worker identity (to find trials whose worker died)


def _proc_start(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return ""


def worker_identity() -> dict[str, Any]:
    return {"host": socket.gethostname(), "pid": os.getpid(), "start": _proc_start(os.getpid())}


def worker_alive(identity: dict[str, Any] | None) -> bool | None:
    """True/False for a worker on this host; None (unknown) for another host."""
    if not identity or identity.get("host") != socket.gethostname():
        return None
    pid = int(identity.get("pid", 0))
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    start = identity.get("start")
    return not start or _proc_start(pid) == start


# --- the study


def study_description(config: SweepConfig, space: Any) -> dict[str, Any]:
    return {
        "method": config.method,
        "task": config.task,
        "budget": config.budget,
        "mode": config.mode,
        "seeds": list(config.seeds),
        "space": space.name,
        "space_fingerprint": space.fingerprint(),
        "fixed": {k: v for k, v in space.fixed},
    }


def distributions_for(config: SweepConfig, space: Any) -> dict[str, Any]:
    if config.mode == "grid":
        from harness.sweep.one_at_a_time import grid_distributions

        return grid_distributions(space)
    return {name: p.distribution() for name, p in space.params.items()}


@dataclass
class PrepareReport:
    existing: int
    stale_failed: int
    enqueued: int
    counts: dict[str, int]
    note: str = ""


def count_states(trials: list[optuna.trial.FrozenTrial]) -> dict[str, int]:
    counts = {state.name: 0 for state in TrialState}
    for t in trials:
        counts[t.state.name] += 1
    return counts


def fail_dead_trials(study: optuna.Study, storage: optuna.storages.BaseStorage, found_by: str) -> int:
    """Mark FAIL, with why, the RUNNING trials whose worker is gone (same host: process check;
    RDB: heartbeat), and mark failed the run folder each left `running`. Returns how many."""
    running = {t._trial_id for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))}
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = t.user_attrs.get("worker") or {}
        if worker_alive(worker) is False:
            reason = f"its worker process died mid-trial (pid {worker.get('pid', '?')} on {worker.get('host', '?')}; {found_by})"
            try:
                storage.set_trial_user_attr(t._trial_id, "fail_reason", reason)  # before the state: a finished trial takes no attrs
                storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
            except optuna.exceptions.UpdateFinishedTrialError:
                pass
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)  # RDB: workers on any host whose heartbeat stopped
    dead = [t for t in study.get_trials(deepcopy=False) if t._trial_id in running and t.state == TrialState.FAIL]
    for t in dead:
        fail_abandoned_runs(t, t.user_attrs.get("fail_reason") or f"its worker stopped sending heartbeats ({found_by})")
    return len(dead)


def fail_abandoned_runs(trial: optuna.trial.FrozenTrial, reason: str) -> list[Path]:
    """The trial's run folders that still say `running` but that no process holds: failed, with
    why (they stay partial and resume from their last checkpoint)."""
    from harness.records.store import RunFolder

    marked = []
    for run_id in trial.user_attrs.get("run_ids") or []:
        folder = RunFolder(Path(trial.user_attrs.get("results", ".")) / run_id)
        if folder.status().get("state") != "running" or folder.is_locked():
            continue
        try:
            with folder.lock():
                folder.mark_failed(f"killed: {reason}")
        except UserError:  # taken by another process just now: it is that one's run
            continue
        marked.append(folder.path)
    return marked


def reap_dead_workers(config: SweepConfig) -> int:
    """After the workers of a launch ended: fail the trials a killed worker left RUNNING."""
    storage = open_storage(config.storage, config.heartbeat_s)
    with study_lock(config.storage, storage, config.study):
        study = optuna.load_study(study_name=config.study, storage=storage)
        return fail_dead_trials(study, storage, "found when this launch's workers ended")


def prepare_study(config: SweepConfig) -> tuple[optuna.Study, PrepareReport]:
    """Create or resume the study and fill it with WAITING slots up to the cap."""
    from harness.sweep.one_at_a_time import one_at_a_time_points

    space = config.space()
    storage = open_storage(config.storage, config.heartbeat_s)
    description = study_description(config, space)
    with study_lock(config.storage, storage, config.study):
        study = optuna.create_study(storage=storage, study_name=config.study, direction="maximize", load_if_exists=True)
        existing = study.user_attrs.get(ATTR)
        if existing is None:
            study.set_user_attr(ATTR, description)
        elif existing != description:
            diff = sorted(k for k in description if existing.get(k) != description.get(k))
            raise UserError(
                f"study {config.study!r} in {redact(config.storage)} was made with different {', '.join(diff)} ({', '.join(f'{k}={existing.get(k)!r}' for k in diff)}): give --study NEW_NAME"
            )
        command = redact(config.command)
        study.set_user_attr("command", command)  # the latest launch; all of them in "commands"
        study.set_user_attr("commands", (list(study.user_attrs.get("commands", [])) + [command])[-50:])
        study.set_user_attr("results", config.results)
        config.launch = int(study.user_attrs.get("launches", 0))
        study.set_user_attr("launches", config.launch + 1)
        before = len(study.get_trials(deepcopy=False))
        stale = fail_dead_trials(study, storage, "found by the next launch")
        trials = study.get_trials(deepcopy=False)
        live = [t for t in trials if t.state in LIVE_STATES]
        enqueued = 0
        note = ""
        if config.mode == "grid":
            points = one_at_a_time_points(space)[: config.cap]
            covered = {_params_key(t.system_attrs.get("fixed_params", t.params)) for t in live}
            for point in points:
                if point.key() not in covered:
                    study.enqueue_trial(point.params, user_attrs={"varied": point.varied})
                    enqueued += 1
        else:
            deficit = config.cap - len(live)
            for _ in range(max(0, deficit)):
                study.enqueue_trial({})
                enqueued += 1
            if deficit < 0:
                note = f"the study already has {len(live)} live trials, more than --trials {config.cap}: nothing added"
        counts = count_states(study.get_trials(deepcopy=False))
    return study, PrepareReport(before, stale, enqueued, counts, note)


def _params_key(params: dict[str, Any]) -> tuple:
    return tuple(sorted((k, repr(v)) for k, v in (params or {}).items()))


def claim_trial(study: optuna.Study, storage: optuna.storages.BaseStorage) -> optuna.Trial | None:
    """Atomically take a WAITING slot (WAITING -> RUNNING); None when there is none left."""
    for frozen in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
        try:
            if storage.set_trial_state_values(frozen._trial_id, TrialState.RUNNING):
                return optuna.Trial(study, frozen._trial_id)
        except optuna.exceptions.UpdateFinishedTrialError:
            continue
    return None


def release_trial(study: optuna.Study, trial: optuna.Trial, reason: str) -> None:
    """An interrupted trial: enqueue a replacement slot (same fixed params), then FAIL it."""
    frozen = study._storage.get_trial(trial._trial_id)
    if frozen.state.is_finished():
        return
    fixed = frozen.system_attrs.get("fixed_params") or {}
    user = {"varied": frozen.user_attrs["varied"]} if "varied" in frozen.user_attrs else None
    study.enqueue_trial(fixed, user_attrs=user)
    study._storage.set_trial_user_attr(trial._trial_id, "interrupted", reason)
    study.tell(trial, state=TrialState.FAIL, skip_if_finished=True)


class Heartbeat:
    """Records the RDB heartbeat of a running trial (what optimize() does, for our ask/tell loop)."""

    def __init__(self, storage: optuna.storages.BaseStorage, trial_id: int) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if optuna.storages._heartbeat.is_heartbeat_enabled(storage):
            interval = storage.get_heartbeat_interval()  # type: ignore[attr-defined]

            def beat() -> None:
                while True:
                    try:
                        storage.record_heartbeat(trial_id)  # type: ignore[attr-defined]
                    except Exception:  # noqa: BLE001 - a missed beat is not fatal
                        pass
                    if self._stop.wait(interval):
                        return

            self._thread = threading.Thread(target=beat, daemon=True, name=f"heartbeat-{trial_id}")
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)


def sampler_seed(config: SweepConfig, space: Any, worker_index: int) -> int:
    """Distinct for every (space seed, launch of the study, worker): no launch or worker repeats
    another's random start-up trials; the same history gives the same seeds."""
    import numpy as np

    return int(np.random.SeedSequence([int(space.sampler.get("seed", 0)), config.launch, worker_index]).generate_state(1)[0])


def make_sampler(config: SweepConfig, space: Any, worker_index: int) -> optuna.samplers.BaseSampler:
    seed = sampler_seed(config, space, worker_index)
    if config.mode == "grid":
        return optuna.samplers.RandomSampler(seed=seed)  # every param of a grid slot is fixed
    n_startup = int(space.sampler.get("n_startup_trials", min(10, max(2, config.cap // 4))))
    with warnings.catch_warnings():  # constant_liar (parallel workers) is "experimental" in Optuna
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=n_startup, constant_liar=True, multivariate=bool(space.sampler.get("multivariate", False)))


def make_pruner(config: SweepConfig, space: Any, evals: int) -> optuna.pruners.BasePruner:
    spec = space.pruner
    if config.mode == "grid" or spec.get("type", "median") == "none" or len(config.seeds) < 2:
        return optuna.pruners.NopPruner()
    warmup_seeds = max(1, int(spec.get("n_warmup_seeds", 1)))
    return optuna.pruners.MedianPruner(n_startup_trials=int(spec.get("n_startup_trials", 5)), n_warmup_steps=warmup_seeds * evals - 1)


_current: dict[str, Any] = {}  # the trial this process runs now (for a preemption checkpoint)
MAX_DUPLICATES_IN_A_ROW = 20
PARENT_PID_ENV = "HARNESS_SWEEP_PARENT_PID"  # set by the local launcher: the worker dies with that process


def die_with_parent(parent_pid: int, poll_s: float = 2.0) -> None:
    """SIGTERM this process when `parent_pid` (its parent) dies, so no orphan worker keeps
    claiming and running trials after `kill -9` of the sweep. Linux: prctl(PR_SET_PDEATHSIG);
    elsewhere a daemon thread that watches the parent. SIGTERM interrupts the current trial
    cleanly (its slot is put back, its run stays partial and resumes)."""
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        armed = sys.platform.startswith("linux") and libc.prctl(1, int(signal.SIGTERM), 0, 0, 0) == 0  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        armed = False
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os.kill(os.getpid(), signal.SIGTERM)
        return
    if armed:
        return

    def watch() -> None:
        while os.getppid() == parent_pid:
            threading.Event().wait(poll_s)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, daemon=True, name="die-with-parent").start()


def release_current(reason: str) -> None:
    if _current:
        try:
            release_trial(_current["study"], _current["trial"], reason)
        except Exception:  # noqa: BLE001 - best effort: the next launch fails it anyway
            pass
        _current.clear()


def run_worker(config: SweepConfig, worker_index: int = 0, handle_signals: bool = True, on_trial_done: Callable[[], None] | None = None) -> dict[str, int]:
    """Claim and run slots until none is left. Returns counts of what this worker did.

    With `handle_signals` (and in the main thread), SIGTERM/SIGINT interrupt the current trial
    cleanly (its slot is put back) for the duration of the call."""
    import signal

    if not (handle_signals and threading.current_thread() is threading.main_thread()):
        return _work(config, worker_index, on_trial_done)
    from harness.launch.job_file import install_stop_handlers, reset_stopping

    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
    install_stop_handlers()
    try:
        return _work(config, worker_index, on_trial_done)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        reset_stopping()


def _work(config: SweepConfig, worker_index: int, on_trial_done: Callable[[], None] | None) -> dict[str, int]:
    from harness.launch.job_file import JobInterrupted, job_in_progress, stopping
    from harness.plugins import import_modules
    from harness.protocol.budget import get_budget
    from harness.sweep.objective import DuplicateTrial, TrialObjective, TrialSettings
    from harness.task_api import HardwareStopped

    os.environ.update(config.env)
    import_modules(config.imports)
    space = config.space()
    storage = open_storage(config.storage, config.heartbeat_s)
    evals = len(get_budget(config.budget).eval_points())
    study = optuna.load_study(study_name=config.study, storage=storage, sampler=make_sampler(config, space, worker_index), pruner=make_pruner(config, space, evals))
    settings = TrialSettings(
        method=config.method,
        task=config.task,
        budget=config.budget,
        seeds=list(config.seeds),
        distributions=distributions_for(config, space),
        fixed={k: v for k, v in space.fixed},
        results=config.results,
        data_dir=config.data_dir,
        device=config.device,
        command=redact(config.command),
        prune=config.mode != "grid",
        mode=config.mode,
    )
    objective = TrialObjective(settings)
    done = {"complete": 0, "pruned": 0, "failed": 0, "interrupted": 0, "duplicates": 0}
    duplicates_in_a_row = 0
    while not stopping():
        try:
            trial = claim_trial(study, storage)
        except KeyboardInterrupt:
            release_current("interrupted while claiming a slot")
            break
        if trial is None:
            break
        _current.update(study=study, trial=trial)
        heartbeat = Heartbeat(storage, trial._trial_id)
        try:
            trial.set_user_attr("worker", worker_identity() | {"index": worker_index})
            with job_in_progress():
                value = objective(trial)
        except DuplicateTrial as exc:
            duplicates_in_a_row += 1
            replaced = duplicates_in_a_row <= MAX_DUPLICATES_IN_A_ROW
            if replaced:
                study.enqueue_trial({})  # the slot goes back: the sampler, moved on, draws new params
            trial.set_user_attr("duplicate_of", exc.number)
            trial.set_user_attr("fail_reason", f"{exc}: not run again" + ("; a new slot was enqueued" if replaced else f"; {MAX_DUPLICATES_IN_A_ROW} duplicates in a row, so no new slot (the space may be exhausted)"))
            study.tell(trial, state=TrialState.FAIL, skip_if_finished=True)
            done["duplicates"] += 1
            continue
        except optuna.TrialPruned as exc:
            trial.set_user_attr("pruned", str(exc))
            study.tell(trial, state=TrialState.PRUNED, skip_if_finished=True)
            done["pruned"] += 1
        except KeyboardInterrupt as exc:  # JobInterrupted (SIGTERM/SIGINT) or a Ray cancel
            heartbeat.stop()
            release_current(f"interrupted ({exc or type(exc).__name__}); a replacement slot was enqueued")
            done["interrupted"] += 1
            if isinstance(exc, JobInterrupted):
                break
            raise
        except HardwareStopped as exc:  # a real robot stopped for safety: no further trial may touch it
            trial.set_user_attr("fail_reason", f"safety stop: {exc}")
            study.tell(trial, state=TrialState.FAIL, skip_if_finished=True)
            raise
        except Exception as exc:  # noqa: BLE001 - a failing trial must not stop the sweep
            trial.set_user_attr("fail_reason", f"{type(exc).__name__}: {exc}")
            trial.set_user_attr("traceback", traceback.format_exc()[-4000:])
            study.tell(trial, state=TrialState.FAIL, skip_if_finished=True)
            done["failed"] += 1
        else:
            study.tell(trial, value, skip_if_finished=True)
            done["complete"] += 1
        finally:
            heartbeat.stop()
            _current.clear()
        duplicates_in_a_row = 0
        if on_trial_done is not None:
            on_trial_done()
    done["stopped"] = int(stopping())
    return done


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print("usage: python -m harness.sweep.study WORKER_CONFIG.json [--worker-index I]")
        return 0 if args else 2
    index = 0
    if "--worker-index" in args:
        at = args.index("--worker-index")
        index = int(args[at + 1])
        del args[at : at + 2]
    if os.environ.get(PARENT_PID_ENV):
        die_with_parent(int(os.environ[PARENT_PID_ENV]))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        done = run_worker(SweepConfig.read(args[0]), index)
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"worker": index, **done}), flush=True)
    return 130 if done["interrupted"] or done["stopped"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
