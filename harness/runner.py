"""One run: validate -> store (skip if done / resume if partial) -> offline logs -> method.train
-> records -> summary. Everything a user can get wrong is checked before any file is written."""

from __future__ import annotations

import os
import platform
import socket
import sys
import traceback
from collections.abc import Callable
from contextlib import closing, nullcontext
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rich.progress import Progress

from harness.console.progress import progress_bar
from harness.dataset import OfflineDataset
from harness.errors import UserError
from harness.interrupts import interrupt_behind
from harness.jobs import check_task_views
from harness.logs.cache import LogsSpec, default_data_dir, load_or_make_logs, load_user_logs
from harness.method_api import TaskInfo, TrainContext
from harness.method_config import resolve_config
from harness.protocol.budget import Budget, get_budget
from harness.protocol.determinism import apply_determinism, resolve_deterministic
from harness.protocol.device_options import DEVICES, DeviceOptions
from harness.protocol.episode_end import EpisodeEnd, check_episode_end, end_trajectories
from harness.protocol.one_env import OneEnv
from harness.protocol.rng_state import seed_everything
from harness.protocol.spec import RunSpec
from harness.protocol.vector_evaluation import make_eval_vector_env
from harness.records.atomic_files import write_json_atomic
from harness.records.checkpoint_file import check_loadable
from harness.records.device_segments import check_resume, new_segment, recorded_segments
from harness.records.git_info import harness_commit
from harness.records.recorded_budget import check_recorded_budget
from harness.records.simulator_log import route_mujoco_log
from harness.records.store import DONE, PARTIAL, RUNNING, RunFolder, RunStore
from harness.registry import get_method, get_task
from harness.run_profile import profiling, section
from harness.task_api import Task


@dataclass
class RunOutcome:
    spec: RunSpec
    state: str  # done, skipped, failed
    folder: Path
    summary: dict[str, Any] | None = None
    reason: str = ""
    device: str = ""  # the device the run ran on (its last segment's, for a skipped run)


def resolve_device(device: str) -> str:
    if device not in DEVICES:
        raise UserError(f"unknown device {device!r} (valid: {', '.join(DEVICES)})")
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise UserError("--device cuda: no CUDA device is available here (valid: auto, cpu)")
    return device


def summarise(folder_eval_csv: Path, budget_online_steps: int, wall_s: float) -> dict[str, Any]:
    import pandas as pd

    evals = pd.read_csv(folder_eval_csv)
    final = evals.iloc[-1]
    return {
        "headline": "final_success_once",
        "final_success_once": float(final["success_once"]),
        "final_success_at_end": float(final["success_at_end"]),
        "final_return": float(final["return"]),
        "final_length": float(final["length"]),
        "mean_success_once_over_evals": float(evals["success_once"].mean()),
        "evaluations": int(len(evals)),
        "env_steps": int(budget_online_steps),
        "wall_s": round(wall_s, 3),
    } | _variants(folder_eval_csv.with_name("variants.csv"))


def _variants(path: Path) -> dict[str, Any]:
    """{"variants": {name: its last variants.csv row}} when the method evaluated other policies."""
    import pandas as pd

    if not path.exists() or path.stat().st_size == 0:
        return {}
    rows = pd.read_csv(path).groupby("variant", sort=True).tail(1)
    return {"variants": {str(r.pop("variant")): {k: (v.item() if hasattr(v, "item") else v) for k, v in r.items() if pd.notna(v)} for r in rows.to_dict("records")}}


def load_run_dataset(task: Task, budget: Budget, data_dir: Path | None, dataset_path: Path | None) -> OfflineDataset:
    """The run's offline logs: the user's file (checked against the task's spaces), or the
    task's shared logs for this budget, made first if they are not cached yet; under the
    budget's episode end (with `end_on_success`, each trajectory cut after its first success,
    with the success credit: harness/protocol/episode_end.py). The files on disk are recorded to the
    horizon and shared by runs with and without `end_on_success`; only what the run loads is cut."""
    budget = budget.for_task(task)  # the task's calibration of the profile (a no-op when applied already)
    check_episode_end(budget, task)
    horizon = budget.horizon_for(task.name, task.default_horizon)
    if dataset_path is None:
        dataset = load_or_make_logs(task, LogsSpec.from_budget(task, budget), data_dir or default_data_dir())
    else:
        probe = task.make_env(horizon)
        try:
            obs_keys = list(getattr(probe.unwrapped, "obs_keys", ())) or None
            dataset = load_user_logs(dataset_path, probe.observation_space.shape[0], probe.action_space.shape[0], obs_keys)
        finally:
            probe.close()
    return end_trajectories(dataset, EpisodeEnd.from_budget(budget, horizon, task.max_step_reward))


def preflight(specs: list[RunSpec], data_dir: Path | None = None, dataset_path: Path | None = None) -> None:
    """Before launching a grid: every task can run here and every dataset is readable (and the
    shared logs are made once, here, rather than by several workers at once). Raises UserError."""
    for task_name, budget_name in sorted({(s.task, s.budget) for s in specs}):
        task = get_task(task_name)
        task.check_available()
        load_run_dataset(task, get_budget(budget_name, task), data_dir, dataset_path)


def run_one(
    spec: RunSpec,
    results: Path | str = "results",
    data_dir: Path | None = None,
    device: str = "auto",
    command: str = "",
    dataset_path: Path | None = None,
    checkpoint_every_s: float | None = None,
    show_progress: bool = True,
    options: DeviceOptions | None = None,
    torch_threads: int | None = None,
    eval_workers: int = 1,
    profile: bool = False,
) -> RunOutcome:
    """`options`: determinism, simulator backends, device changes on resume (defaults:
    DeviceOptions()); `torch_threads`: intra-op threads (default $HARNESS_TORCH_THREADS, else 1);
    `eval_workers`: subprocesses of the batched evaluator (1: in this process); `profile`:
    write profile.json (harness/run_profile.py). Neither of the last two is part of the run id:
    they change how fast the records are made, not the records."""
    with profiling(profile) as run_profile:
        outcome = _run_one(spec, results, data_dir, device, command, dataset_path, checkpoint_every_s, show_progress, options, torch_threads, eval_workers)
        if run_profile is not None and outcome.state == "done":
            resumed = bool(RunStore(results).folder(spec).status().get("resumed_at"))
            write_json_atomic(outcome.folder / PROFILE_FILE, run_profile.to_dict(run_id=spec.run_id, eval_workers=eval_workers, resumed=resumed))
    return outcome


PROFILE_FILE = "profile.json"


def _run_one(
    spec: RunSpec,
    results: Path | str,
    data_dir: Path | None,
    device: str,
    command: str,
    dataset_path: Path | None,
    checkpoint_every_s: float | None,
    show_progress: bool,
    options: DeviceOptions | None,
    torch_threads: int | None,
    eval_workers: int,
) -> RunOutcome:
    # --- validation: nothing is written before all of this passes
    if checkpoint_every_s is None:
        checkpoint_every_s = float(os.environ.get("HARNESS_CHECKPOINT_EVERY_S", "60"))
    if eval_workers < 1:
        raise UserError(f"--eval-workers {eval_workers}: must be >= 1 (or auto)")
    method_cls, task, budget, config, device = _resolve_run(spec, device)
    options = options or DeviceOptions()
    options.check()
    env_options = task.sim_options(options.sim_backend, options.render_backend)
    threads = int(torch_threads or os.environ.get("HARNESS_TORCH_THREADS", "1"))
    deterministic = resolve_deterministic(device, options.deterministic)
    segment = new_segment(device, deterministic, threads, env_options.get("sim_backend", "cpu"), env_options.get("render_backend", "default"))
    folder = RunStore(results).folder(spec)
    state = folder.state()
    if state == DONE or (state == PARTIAL and (folder.last_checkpoint.exists() or folder.backup_checkpoint.exists())):
        check_recorded_budget(folder, spec.run_id, budget)  # made under other protocol fields: refused
    if state == DONE:
        return _skipped(spec, folder)
    if state == RUNNING:
        raise UserError(f"run {spec.run_id} is being run by another process right now")
    task.check_available()
    horizon = budget.horizon_for(task.name, task.default_horizon)
    with section("offline_logs"):
        dataset = load_run_dataset(task, budget, data_dir, dataset_path)
    task_info = TaskInfo(task.name, task.suite, tuple(task.stage_names), horizon, dataset.obs_dim, dataset.act_dim, task.image_shape, task.max_step_reward)

    # --- the run: the state read before (to skip a finished run without loading its dataset) is
    # only a hint; the lock is taken first and the state read again under it, so a process that
    # finished this run in between is not entered a second time
    with folder.lock():
        state = folder.state(lock_held=True)
        if state == DONE:
            return _skipped(spec, folder)
        resuming, notes = _open_run_folder(folder, state, spec, config, budget, horizon, dataset, segment, options.allow_device_change, command)
        route_mujoco_log(folder.path)
        apply_determinism(deterministic)
        seed_everything(spec.seed)
        torch.set_num_threads(threads)
        env_factory, eval_env_factory, eval_vector_factory, one_env = _env_factories(task, horizon, env_options, eval_workers)
        with progress_bar() as progress, closing(one_env) if one_env is not None else nullcontext():
            on_progress = _progress_callback(progress, spec.method, budget, show_progress)
            ctx = TrainContext(
                spec=spec,
                config=config,
                budget=budget,
                task_info=task_info,
                dataset=dataset,
                folder=folder,
                env_factory=env_factory,
                eval_env_factory=eval_env_factory,
                eval_vector_factory=eval_vector_factory,
                eval_workers=eval_workers,
                device=device,
                on_progress=on_progress,
                goal_view=task.goal_view,
                primitive_view=task.primitive_view,
                checkpoint_every_s=checkpoint_every_s,
            )
            ctx.log(f"{'resuming' if resuming else 'starting'} {spec.run_id} on {describe_segment(segment)}")
            for note in notes:
                ctx.log(note)
            _train_or_record_failure(method_cls, ctx)
            wall = ctx.wall_s
        summary = _finish_run(folder, budget, ctx, wall)
    return RunOutcome(spec, "done", folder.path, summary, device=device)


def _env_factories(task: Task, horizon: int, env_options: dict[str, Any], eval_workers: int) -> tuple[Callable[[], Any], Callable[[], Any], Callable[[int], Any] | None, OneEnv | None]:
    """The run's training env, evaluation env and evaluation vector factories. A single-instance
    task (a real arm) gets one env for all of them and no vector: its batched policies are
    evaluated episode after episode through that env (harness/protocol/one_env.py)."""
    make = lambda: task.make_env(horizon, **env_options)  # noqa: E731
    if task.single_instance:
        one = OneEnv(make)
        return one.view, one.view, None, one
    return make, make, lambda num_envs: make_eval_vector_env(task, horizon, num_envs, eval_workers, **env_options), None


def describe_segment(segment: dict[str, Any]) -> str:
    """`cpu (deterministic, 2 torch threads, sim backend cpu)`: a run's device in one phrase."""
    return f"{segment['device']} ({'deterministic' if segment['deterministic'] else 'not deterministic'}, {segment['torch_threads']} torch thread(s), sim backend {segment['sim_backend']})"


def _skipped(spec: RunSpec, folder: RunFolder) -> RunOutcome:
    segments = recorded_segments(folder)
    device = str(segments[-1].get("device", "")) if segments else ""
    return RunOutcome(spec, "skipped", folder.path, folder.read_json(folder.summary_file), "already done", device=device)


def _resolve_run(spec: RunSpec, device: str) -> tuple[type, Task, Budget, dict[str, Any], str]:
    """The run's method class, task, budget, resolved config and device. Raises UserError on an
    unknown name, a config the method rejects or an unusable device; reads and writes no run file."""
    method_cls = get_method(spec.method)
    task = get_task(spec.task)
    budget = get_budget(spec.budget, task)  # with the task's calibration of the profile, if any
    config = resolve_config(spec.method, spec.task, spec.budget, spec.overrides)
    method_cls.check_config(config)
    check_task_views(spec.method, spec.task)
    check_episode_end(budget, task)
    return method_cls, task, budget, config, resolve_device(device)


def _open_run_folder(
    folder: RunFolder, state: str, spec: RunSpec, config: dict[str, Any], budget: Budget, horizon: int, dataset: OfflineDataset, segment: dict[str, Any], allow_device_change: bool, command: str
) -> tuple[bool, list[str]]:
    """Under the folder's lock: resume a partial run that has a checkpoint (else wipe it), write
    spec.json and config.json, and mark the run as running, with this process's device segment.
    Returns whether it resumes and the log lines about a device change. A resume on another
    device or sim backend raises UserError before anything is written (harness/records/device_segments.py)."""
    resuming = state == PARTIAL and folder.load_checkpoint() is not None
    previous_segments = recorded_segments(folder) if resuming else []
    notes = check_resume(spec.run_id, previous_segments, segment, allow_device_change)
    if state == PARTIAL and not resuming:
        folder.reset()
    first = previous_segments[0] if previous_segments else segment
    write_json_atomic(folder.spec_file, spec.to_dict())
    write_json_atomic(
        folder.config_file,
        {
            "config": config,
            "budget": budget.to_dict(),
            "horizon": horizon,
            "dataset": {"path": dataset.path, "sha256": dataset.sha256, "episodes": len(dataset.trajectories)},
            "device": first["device"],  # the device the run started on; every segment's is in status.json
            "deterministic": first.get("deterministic", segment["deterministic"]),
            "sim_backend": first.get("sim_backend", segment["sim_backend"]),
        },
    )
    previous = folder.status()
    folder.write_status(
        state="running",
        reason="",
        command=command or " ".join(sys.argv),
        git_commit=harness_commit(),
        started_at=previous.get("started_at") or _now(),
        resumed_at=(previous.get("resumed_at", []) + [_now()]) if resuming else previous.get("resumed_at", []),
        host=socket.gethostname(),
        versions={"python": platform.python_version(), "torch": torch.__version__, "numpy": np.__version__},
        pid=os.getpid(),
        segments=previous_segments + [segment],
    )
    return resuming, notes


def check_resumes(specs: list[RunSpec], results: Path | str, device: str, options: DeviceOptions) -> None:
    """Before launching on this machine: a partial run (with a checkpoint) whose recorded device
    or sim backend differs from what it would resume on, or whose checkpoint names code
    (harness/records/checkpoint_file.py), and a finished or resumable run recorded under other
    budget fields (harness/records/recorded_budget.py), raise the one-line UserError here, rather
    than as a failed job after the launch (`run_one` checks again under the run's lock)."""
    device = resolve_device(device)
    store = RunStore(results)
    for spec in specs:
        folder = store.folder(spec)
        checkpoints = [path for path in (folder.last_checkpoint, folder.backup_checkpoint) if path.exists()]
        state = folder.state()
        if state == DONE or (state == PARTIAL and checkpoints):
            check_recorded_budget(folder, spec.run_id, get_budget(spec.budget, get_task(spec.task)))
        if state != PARTIAL or not checkpoints:
            continue
        for path in checkpoints:
            check_loadable(path)
        env_options = get_task(spec.task).sim_options(options.sim_backend, options.render_backend)
        deterministic = resolve_deterministic(device, options.deterministic)
        segment = new_segment(device, deterministic, 1, env_options.get("sim_backend", "cpu"), env_options.get("render_backend", "default"))
        check_resume(spec.run_id, recorded_segments(folder), segment, options.allow_device_change)


def _progress_callback(progress: Progress, method: str, budget: Budget, show_progress: bool) -> Callable[[TrainContext], None]:
    """Adds the offline (grad steps) and online (env steps) bars; returns the callback that moves them."""
    offline_bar = progress.add_task(f"{method} offline", total=max(budget.offline_steps, 1), info="grad steps", visible=show_progress)
    online_bar = progress.add_task(f"{method} online", total=budget.online_steps, info="env steps", visible=show_progress)

    def on_progress(ctx: TrainContext) -> None:
        progress.update(offline_bar, completed=ctx.offline_step if budget.offline_steps else 1)
        progress.update(online_bar, completed=ctx.env_steps, info=f"env steps, evals {ctx.evals_done}/{len(budget.eval_points())}")

    return on_progress


def _train_or_record_failure(method_cls: type, ctx: TrainContext) -> None:
    """Trains a fresh method, checks it ran every evaluation and used every online env step, and
    closes ctx. On any exception (KeyboardInterrupt included) it logs the traceback, marks
    status.json failed, closes ctx and re-raises."""
    method, budget = ctx.spec.method, ctx.budget
    try:
        method_cls().train(ctx)
        if ctx.env_steps != budget.online_steps:
            raise RuntimeError(f"method {method!r} used {ctx.env_steps} of {budget.online_steps} online env steps")
        missing = len(budget.eval_points()) - ctx.evals_done
        if missing:
            raise RuntimeError(f"method {method!r} ended with {missing} of {len(budget.eval_points())} evaluations not run")
    except BaseException as exc:
        stop = interrupt_behind(exc)  # a stop signal that compiled code wrapped is still a stop
        reason = f"{type(stop or exc).__name__}: {stop or exc}"
        ctx.log("failed: " + reason + "\n" + traceback.format_exc())
        ctx.folder.mark_failed(reason)
        ctx.close()
        raise
    ctx.close()


def _finish_run(folder: RunFolder, budget: Budget, ctx: TrainContext, wall: float) -> dict[str, Any]:
    """Writes summary.json from eval.csv, marks the run done and logs the headline; returns the summary."""
    summary = summarise(folder.csv("eval"), budget.online_steps, wall)
    write_json_atomic(folder.summary_file, summary)
    folder.write_status(state="done", finished_at=_now(), wall_s=round(wall, 3))
    ctx.log(f"done: final success_once={summary['final_success_once']:.3f}")
    return summary


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
