"""`harness sweep`: an Optuna study over a method's hyperparameters, every trial a set of
ordinary run folders (one per seed), on a local pool, Slurm or Ray, resumable.

    harness sweep --method e2dt --task nut_assembly --space sweeps/e2dt_sensitivity.yaml \\
        --trials 40 --seeds-per-trial 3 --budget quick --workers 2
    harness sweep --method e2dt --mode grid                      # one-at-a-time grid
    harness sweep ... --storage postgresql://user@db-host/optuna --launcher slurm --workers 16

Rerunning the same command resumes the study (finished trials are kept, dead workers' trials
are replaced, finished runs are reused) until it has exactly --trials finished trials.
"""

from __future__ import annotations

import os
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from harness.console.acknowledge import ACKNOWLEDGE_HELP, acknowledge_stops
from harness.errors import UserError, unknown_choice

if TYPE_CHECKING:  # heavy modules (optuna, torch) are imported when a sweep runs, not with the CLI
    from harness.launch import SlurmOptions
    from harness.sweep.study import PrepareReport, SweepConfig

LAUNCHERS = ("local", "slurm", "ray")
MODES = ("tpe", "grid")
console = Console()


@dataclass
class SweepResult:
    study: str
    storage: str
    counts: dict[str, int]
    cap: int
    out_dir: Path
    outputs: dict[str, Path]
    prepared: PrepareReport | None = None

    @property
    def finished(self) -> int:
        return self.counts.get("COMPLETE", 0) + self.counts.get("PRUNED", 0)

    @property
    def complete(self) -> bool:
        return self.finished >= self.cap


def resolve_space_path(space: str | None, method: str) -> Path:
    from harness.launch.config_files import find_config_file

    return find_config_file(space or f"{method}_sensitivity", "sweeps", "{}.yaml", "--space")


def build_config(
    method: str | None,
    task: str | None,
    space: str | None,
    trials: int | None,
    seeds_per_trial: int | None,
    budget: str | None,
    storage: str | None,
    study: str | None,
    mode: str | None,
    results: Path,
    data_dir: Path | None,
    device: str,
    overrides: list[str],
    command: str,
    imports: list[str] | None = None,
    heartbeat_s: int = 60,
    obs_mode: str | None = None,
) -> SweepConfig:
    from harness.plugins import default_imports
    from harness.registry import get_method, get_task, task_name_for_obs_mode
    from harness.sweep.space import read_space_file
    from harness.sweep.study import SweepConfig, default_storage

    if space is None and method is None:
        method = "e2dt"
    if space is not None:
        space_path = resolve_space_path(space, method or "")
    else:
        space_path = resolve_space_path(None, method)
    raw = read_space_file(space_path)
    method = method or raw.get("method") or "e2dt"
    get_method(method)
    task = task_name_for_obs_mode(task or raw.get("task") or "nut_assembly", obs_mode)
    get_task(task)
    budget = budget or raw.get("budget") or "quick"
    mode = mode or raw.get("mode") or "tpe"
    if mode not in MODES:
        raise unknown_choice("mode", mode, MODES)
    seeds_per_trial = seeds_per_trial if seeds_per_trial is not None else int(raw.get("seeds_per_trial", 3))
    if seeds_per_trial < 1:
        raise UserError(f"--seeds-per-trial {seeds_per_trial}: must be >= 1")
    results = Path(results).resolve()
    study = study or f"{space_path.stem}-{task}-{budget}-{mode}"
    if not study.replace("-", "").replace("_", "").replace(".", "").isalnum():
        raise UserError(f"--study {study!r}: use letters, digits, '-', '_' and '.' only")
    config = SweepConfig(
        study=study,
        storage=storage or default_storage(results, study),
        method=method,
        task=task,
        budget=budget,
        mode=mode,
        cap=0,
        seeds=list(range(seeds_per_trial)),
        space_path=str(space_path.resolve()),
        results=str(results),
        data_dir=str(Path(data_dir).resolve()) if data_dir else None,
        device=device,
        overrides=list(overrides),
        imports=default_imports() if imports is None else list(imports),
        command=command,
        heartbeat_s=heartbeat_s,
    )
    space_obj = config.space()  # resolves and checks every value against the method's config
    if mode == "grid":
        from harness.sweep.one_at_a_time import one_at_a_time_points

        points = len(one_at_a_time_points(space_obj))
        config.cap = min(points, trials) if trials else points
    else:
        config.cap = trials if trials is not None else int(raw.get("trials", 40))
    if config.cap < 1:
        raise UserError(f"--trials {config.cap}: must be >= 1")
    return config


def run_sweep(
    config: SweepConfig,
    launcher: str = "local",
    workers: int | None = None,
    slurm: SlurmOptions | None = None,
    ray_address: str | None = None,
    ray_cpus_per_worker: float = 1.0,
    show_progress: bool = True,
    report_only: bool = False,
    in_process: bool = True,
) -> SweepResult:
    """Prepare the study, run its workers until every slot is done, write the outputs.

    One local worker runs in this process (`in_process`), several as subprocesses."""
    import optuna

    from harness.launch import SlurmOptions, check_launcher, default_workers
    from harness.launch.outcomes import job_progress
    from harness.launch.single_instance import single_instance_limits
    from harness.sweep import launchers as where
    from harness.sweep.outputs import export_study
    from harness.sweep.study import FINISHED_STATES, open_storage, prepare_study, reap_dead_workers, redact

    check_launcher(launcher, workers)
    workers, _ = single_instance_limits([config.task], launcher, workers, None)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    prepared = None
    interrupted: BaseException | None = None
    if not report_only:
        study, prepared = prepare_study(config)
        waiting = prepared.counts.get("WAITING", 0)
        n = max(1, min(workers or default_workers(), waiting)) if waiting else 0
        if n:
            # one torch thread per worker (small models on shared cores are several times
            # faster so); $HARNESS_TORCH_THREADS, when set, wins
            threads = os.environ.get("HARNESS_TORCH_THREADS") or (str(max(1, int(slurm.cpus_per_task))) if launcher == "slurm" and slurm else "1")
            config.env = {"HARNESS_QUIET": "1", "HARNESS_TORCH_THREADS": threads} | config.env
            config_path = config.write()
            already = sum(prepared.counts.get(s.name, 0) for s in FINISHED_STATES)
            with job_progress(config.cap, f"sweep {config.study} ({n} worker(s) on {launcher})", visible=show_progress) as progress:
                progress.advance(already)
                watcher = where.StudyWatcher(config, progress, already)
                try:
                    if launcher == "local" and n == 1 and in_process:
                        where.run_in_process(config, watcher)
                    elif launcher == "local":
                        where.run_local_workers(config_path, config, n, watcher)
                    elif launcher == "slurm":
                        where.run_slurm_workers(config_path, config, n, slurm or SlurmOptions(), watcher)
                    else:
                        where.run_ray_workers(config, n, ray_address, ray_cpus_per_worker, watcher)
                except where.SweepInterrupted as exc:
                    interrupted = exc
            if interrupted is None:
                reap_dead_workers(config)  # a worker killed outright left its trial RUNNING: FAIL it, with why
    storage = open_storage(config.storage, config.heartbeat_s)
    try:
        study = optuna.load_study(study_name=config.study, storage=storage)
    except KeyError:
        raise UserError(f"--study {config.study}: no such study in {redact(config.storage)}") from None
    outputs = export_study(study, config.space(), config.mode, config.out_dir, {"storage": redact(config.storage), "cap": config.cap, "mode": config.mode, "seeds": config.seeds})
    counts = {s.name: 0 for s in optuna.trial.TrialState}
    for t in study.get_trials(deepcopy=False):
        counts[t.state.name] += 1
    result = SweepResult(config.study, redact(config.storage), counts, config.cap, config.out_dir, outputs, prepared)
    if interrupted is not None:
        raise SweepStopped(result, str(interrupted)) from None
    return result


class SweepStopped(KeyboardInterrupt):
    def __init__(self, result: SweepResult, message: str = "") -> None:
        super().__init__(message or "interrupted")
        self.result = result
        self.message = message


def summary_table(result: SweepResult, config: SweepConfig) -> Table:
    import optuna

    from harness.sweep.study import open_storage

    study = optuna.load_study(study_name=result.study, storage=open_storage(config.storage, config.heartbeat_s))
    counts = ", ".join(f"{n} {s.lower()}" for s, n in result.counts.items() if n)
    table = Table(title=f"study {result.study}: {result.finished}/{result.cap} finished ({counts})")
    trials = study.get_trials(deepcopy=False)
    names = list(dict.fromkeys(k for t in trials for k in t.params))
    for col in ("trial", "state", "value", *names, "note"):
        table.add_column(col, overflow="fold")
    for t in trials:
        note = t.user_attrs.get("fail_reason") or t.user_attrs.get("interrupted") or t.user_attrs.get("pruned") or t.user_attrs.get("varied", "")
        value = "-" if t.value is None else f"{t.value:.3f}"
        table.add_row(str(t.number), t.state.name.lower(), value, *[_fmt(t.params.get(n)) for n in names], str(note))
    return table


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "-" if value is None else str(value)


def sweep_command(
    method: Annotated[str | None, typer.Option(help="method whose hyperparameters are swept (default: the space's, else e2dt)")] = None,
    task: Annotated[str | None, typer.Option(help="task (default: the space's, else nut_assembly)")] = None,
    obs_mode: Annotated[str | None, typer.Option(help="observation mode of the task: state, rgbd (ManiSkill) or rgb (myCobot and its sim twins); default: the task's")] = None,
    space: Annotated[str | None, typer.Option(help="search space: a YAML path or a name in sweeps/ (default: sweeps/<method>_sensitivity.yaml)")] = None,
    trials: Annotated[int | None, typer.Option(help="finished trials the study ends with (tpe; default: the space's, else 40); grid: at most this many points")] = None,
    seeds_per_trial: Annotated[int | None, typer.Option(help="seeds (0..n-1) per trial; the objective is their mean final success (default: the space's, else 3)")] = None,
    budget: Annotated[str | None, typer.Option(help="budget profile of every run (default: the space's, else quick)")] = None,
    storage: Annotated[str | None, typer.Option(help="Optuna storage: a journal file path (default <results>/sweeps/<study>.log) or a URL, e.g. postgresql://user@host/db")] = None,
    study: Annotated[str | None, typer.Option(help="study name (default <space>-<task>-<budget>-<mode>); the same name resumes it")] = None,
    mode: Annotated[str | None, typer.Option(help="tpe (Optuna search) or grid (one-at-a-time over each param's grid values)")] = None,
    launcher: Annotated[str, typer.Option(help="where sweep workers run: " + ", ".join(LAUNCHERS))] = "local",
    workers: Annotated[int | None, typer.Option(help="sweep workers, each running trials one after another (default: CPU count, at most the trials left)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE", help="fixed hyperparameter override key=value for every trial (repeatable)")] = None,
    results: Annotated[Path, typer.Option(help="results folder (runs, and sweeps/<study>/ outputs)")] = Path("results"),
    data_dir: Annotated[Path | None, typer.Option(help="dataset cache folder")] = None,
    device: Annotated[str, typer.Option(help="auto, cpu or cuda")] = "auto",
    slurm_profile: Annotated[str | None, typer.Option(help="Slurm profile: launchers/slurm_<name>.yaml or a YAML path")] = None,
    slurm_partition: Annotated[str | None, typer.Option(help="Slurm partition")] = None,
    slurm_time_min: Annotated[int | None, typer.Option(help="Slurm time limit per worker, minutes")] = None,
    slurm_cpus: Annotated[int | None, typer.Option(help="CPUs per Slurm task")] = None,
    slurm_mem_gb: Annotated[float | None, typer.Option(help="memory per Slurm task, GB")] = None,
    slurm_gpus: Annotated[int | None, typer.Option(help="GPUs per Slurm task")] = None,
    ray_address: Annotated[str | None, typer.Option(help="Ray cluster address (default $RAY_ADDRESS, else a local Ray instance)")] = None,
    ray_cpus: Annotated[float, typer.Option(help="CPUs Ray reserves per sweep worker")] = 1.0,
    report_only: Annotated[bool, typer.Option("--report-only", help="only (re)write the study's outputs, run nothing")] = False,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="show the study plan (params, grid points, storage), run nothing")] = False,
    acknowledge_stop: Annotated[bool, typer.Option("--acknowledge-stop", help=ACKNOWLEDGE_HELP)] = False,
) -> None:
    """Optuna sweep (TPE or one-at-a-time grid) over a method's hyperparameters; resumable."""
    from harness.launch import SlurmOptions
    from harness.launch.single_instance import single_instance_limits
    from harness.registry import get_task
    from harness.task_api import HardwareStopped

    command = "harness " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    config = build_config(method, task, space, trials, seeds_per_trial, budget, storage, study, mode, results, data_dir, device, set_ or [], command, obs_mode=obs_mode)
    if launcher not in LAUNCHERS:
        raise unknown_choice("launcher", launcher, LAUNCHERS)
    if device not in ("auto", "cpu", "cuda"):
        raise UserError(f"unknown device {device!r} (valid: auto, cpu, cuda)")
    slurm = None
    if launcher == "slurm":
        slurm = SlurmOptions.load(slurm_profile, partition=slurm_partition, timeout_min=slurm_time_min, cpus_per_task=slurm_cpus, mem_gb=slurm_mem_gb, gpus_per_node=slurm_gpus)
    workers, _ = single_instance_limits([config.task], launcher, workers, None)  # a real robot: one worker, here
    if dry_run:
        console.print(plan_table(config))
        return
    from harness.records.writable import check_writable

    check_writable(Path(config.results), "--results")
    if acknowledge_stop:
        acknowledge_stops([config.task])
    if not report_only:
        get_task(config.task).check_available()  # e.g. a real arm's latched safety stop refuses here
    try:
        result = run_sweep(config, launcher, workers, slurm, ray_address, ray_cpus, report_only=report_only)
    except HardwareStopped as exc:  # the trial's robot stopped for safety: no further trial ran
        console.print(f"[red]safety stop[/]: {exc}. The sweep stopped (that trial failed, no further trial ran); check the robot, then rerun the same command with --acknowledge-stop.", soft_wrap=True, highlight=False)
        raise SystemExit(1) from None
    except SweepStopped as stop:
        console.print(summary_table(stop.result, config))
        console.print(f"stopped{': ' + stop.message if stop.message else ''}. The study is resumable: run the same command again (interrupted trials were put back as slots; partial runs resume).")
        raise
    console.print(summary_table(result, config))
    console.print(f"outputs in {result.out_dir}: {', '.join(sorted(p.name for p in result.outputs.values()))}")
    if result.prepared and result.prepared.note:
        console.print(result.prepared.note)
    if not result.complete:
        failed = result.counts.get("FAIL", 0)
        console.print(f"[red]{result.finished}/{result.cap} trials finished[/] ({failed} failed trial(s) in the study: see trials.csv fail_reason); run the same command again to retry")
        raise SystemExit(1)


def plan_table(config: SweepConfig) -> Table:
    from harness.sweep.study import redact

    space = config.space()
    table = Table(
        title=f"study {config.study}: {config.mode}, {config.cap} trial(s) x {len(config.seeds)} seed(s) of {config.method} on {config.task} ({config.budget}); storage {redact(config.storage)}"
    )
    for col in ("param", "searched over", "default", "grid values"):
        table.add_column(col, overflow="fold")
    for name, param in space.params.items():
        table.add_row(name, param.describe(), _fmt(space.defaults[name]), ", ".join(_fmt(v) for v in param.grid or ()) or "-")
    if space.fixed:
        table.caption = "fixed for every trial: " + ", ".join(f"{k}={v}" for k, v in space.fixed)
    return table
