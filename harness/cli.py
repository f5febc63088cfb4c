"""`harness`: list, data, run, bench (and the commands later modules add: sweep, report, status, plan)."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer
import yaml
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from harness.console.acknowledge import ACKNOWLEDGE_HELP, acknowledge_stops
from harness.errors import UserError

app = typer.Typer(add_completion=False, no_args_is_help=True, help="E²DT benchmark harness.", context_settings={"help_option_names": ["-h", "--help"]})
console = Console()
err_console = Console(stderr=True)


def _print_version(value: bool) -> None:
    if value:
        from harness import __version__
        from harness.records.git_info import harness_commit

        typer.echo(f"harness {__version__} (git {harness_commit()})")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True, help="print the harness version and git commit, then exit")] = False,
) -> None:
    """E²DT benchmark harness."""


@app.command("list")
def list_command() -> None:
    """Print the registered methods, tasks and budget profiles."""
    from harness.console.tables import name_table, transposed_table
    from harness.method_config import default_config
    from harness.protocol.budget import load_budgets
    from harness.registry import get_method, get_task, method_names, task_names

    rows = []
    for name in method_names():
        method = get_method(name)
        # a method's own docstring (e.g. one row of a table of methods), else its module's
        doc = (method.__dict__.get("__doc__") or sys.modules[method.__module__].__doc__ or "").strip().splitlines()
        rows.append([name, escape(doc[0] if doc else ""), str(len(default_config(name)))])
    console.print(name_table("methods", "name", ("what it is", "hyperparameters"), rows, console.width))
    rows = []
    with_modes: dict[str, list[str]] = {}
    calibrated: list[str] = []
    for name in task_names():
        task = get_task(name)
        for profile, fields in sorted(task.budget_overrides.items()):
            calibrated.append(f"{name} at {profile}: " + ", ".join(f"{k}={v}" for k, v in fields.items()))
        rows.append([name, task.suite, task.paper_name, str(task.default_horizon), ", ".join(task.stage_names)])
        modes = task.obs_modes()
        if modes.get("state") == name:  # list the other modes once, under the state task's name
            for mode, variant in modes.items():
                if variant != name:
                    with_modes.setdefault(mode, []).append(f"{name} -> {variant}")
    console.print(name_table("tasks", "name", ("suite", "paper name", "horizon", "stages"), rows, console.width, whole=("paper name",)))
    for mode, pairs in sorted(with_modes.items()):
        console.print(f"--obs-mode {mode} (default: state) runs: {', '.join(pairs)}", soft_wrap=True, highlight=False)
    fields = ("dataset_episodes", "offline_steps", "online_steps", "eval_every", "eval_episodes", "horizon")
    budgets = load_budgets()
    values = {f: [str(getattr(b, f) if getattr(b, f) is not None else "task") for b in budgets.values()] for f in fields}
    console.print(transposed_table("budget profiles (horizon task: each task's own)", "setting", list(budgets), values))
    powered = [f"{name} {b.final_eval_episodes}" for name, b in budgets.items() if b.final_eval_episodes is not None]
    said = f"{', '.join(powered)}; eval_episodes in the others" if powered else "eval_episodes in every profile"
    console.print(f"final evaluation episodes (final_eval_episodes): {said}", soft_wrap=True, highlight=False)
    said = "; ".join(calibrated) if calibrated else "none (each task runs every profile as it is)"
    console.print(f"task calibrations: {said}", soft_wrap=True, highlight=False, markup=False)


@app.command("data")
def data_command(
    task: Annotated[str, typer.Option(help="task name (see harness list)")],
    obs_mode: Annotated[str | None, typer.Option(help="observation mode: state, rgbd (ManiSkill tasks) or rgb (myCobot and its sim twins); default: the task's")] = None,
    episodes: Annotated[int | None, typer.Option(help="episodes (default: the budget's)")] = None,
    seed: Annotated[int | None, typer.Option(help="dataset seed (default: the budget's)")] = None,
    budget: Annotated[str, typer.Option(help="budget profile giving the mix and horizon")] = "quick",
    data_dir: Annotated[Path | None, typer.Option(help="where datasets are cached (default ./data or $HARNESS_DATA_DIR)")] = None,
    force: Annotated[bool, typer.Option(help="regenerate even if cached")] = False,
    acknowledge_stop: Annotated[bool, typer.Option("--acknowledge-stop", help=ACKNOWLEDGE_HELP)] = False,
) -> None:
    """Make (or show) a task's shared offline logs and print their make-up."""
    from harness.logs.cache import LogsSpec, default_data_dir, load_or_make_logs
    from harness.protocol.budget import get_budget
    from harness.registry import get_task, task_name_for_obs_mode

    task_obj = get_task(task_name_for_obs_mode(task, obs_mode))
    if acknowledge_stop:
        acknowledge_stops([task_obj.name])
    task_obj.check_available()
    if episodes is not None and episodes < 1:
        raise UserError(f"--episodes {episodes}: must be >= 1")
    spec = LogsSpec.from_budget(task_obj, get_budget(budget, task_obj), episodes, seed)
    dataset = load_or_make_logs(task_obj, spec, data_dir or default_data_dir(), force=force)
    table = Table(title=f"offline logs: {dataset.path}")
    stage_names = task_obj.stage_names or tuple(str(i) for i in range(len(dataset.make_up()[0]["max_stage_hist"])))
    for col in ("quality", "episodes", "success rate", "mean return", "mean length", f"episodes by furthest stage ({' / '.join(stage_names)})"):
        table.add_column(col, justify="right")
    for row in dataset.make_up(len(task_obj.stage_names)):
        hist = " / ".join(str(c) for c in row["max_stage_hist"])
        table.add_row(row["quality"], str(row["episodes"]), f"{row['success_rate']:.2f}", f"{row['mean_return']:.2f}", f"{row['mean_length']:.0f}", hist)
    console.print(table)
    console.print(f"{len(dataset.trajectories)} episodes, {dataset.transitions} transitions, sha256 {dataset.sha256[:16]}…")


@app.command("run")
def run_command(
    method: Annotated[str, typer.Option(help="method name(s), comma-separated")] = "e2dt",
    task: Annotated[str, typer.Option(help="task name(s), comma-separated")] = "nut_assembly",
    obs_mode: Annotated[str | None, typer.Option(help="observation mode of every task: state, rgbd (ManiSkill tasks) or rgb (myCobot and its sim twins); default: each task's")] = None,
    seed: Annotated[int | None, typer.Option(help="one seed")] = None,
    seeds: Annotated[str | None, typer.Option(help="seeds: 0-4, or 0,2,5")] = None,
    budget: Annotated[str, typer.Option(help="budget profile: smoke, quick, medium, medium_long, paper, credibility")] = "quick",
    set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE", help="hyperparameter override key=value (repeatable)")] = None,
    results: Annotated[Path, typer.Option(help="results folder")] = Path("results"),
    data_dir: Annotated[Path | None, typer.Option(help="dataset cache folder")] = None,
    dataset: Annotated[Path | None, typer.Option(help="use this robomimic-layout HDF5 file as the offline logs")] = None,
    device: Annotated[str, typer.Option(help="auto, cpu or cuda")] = "auto",
    dry_run: Annotated[bool, typer.Option("--dry-run", help="list the jobs and their state, run nothing")] = False,
    launcher: Annotated[str, typer.Option(help="where jobs run: local (process pool), slurm (submitit job array) or ray")] = "local",
    workers: Annotated[int | None, typer.Option(help="parallel jobs (local: default = CPU count; slurm: array parallelism; ray: tasks in flight)")] = None,
    slurm_profile: Annotated[str | None, typer.Option(help="Slurm profile: launchers/slurm_<name>.yaml or a YAML path")] = None,
    slurm_partition: Annotated[str | None, typer.Option(help="Slurm partition (overrides the profile)")] = None,
    slurm_time_min: Annotated[int | None, typer.Option(help="Slurm time limit per job, minutes")] = None,
    slurm_cpus: Annotated[int | None, typer.Option(help="CPUs per Slurm job (also its torch threads)")] = None,
    slurm_mem_gb: Annotated[float | None, typer.Option(help="memory per Slurm job, GB")] = None,
    slurm_gpus: Annotated[int | None, typer.Option(help="GPUs per Slurm job")] = None,
    ray_address: Annotated[str | None, typer.Option(help="Ray cluster address (default $RAY_ADDRESS, else a local Ray instance)")] = None,
    ray_cpus: Annotated[float, typer.Option(help="CPUs Ray reserves per job")] = 1.0,
    ray_gpus: Annotated[float | None, typer.Option(help="GPUs (or a fraction, e.g. 0.25) Ray reserves per job (default: 1 for cuda, and for auto on a cluster with GPUs)")] = None,
    threads_per_job: Annotated[int | None, typer.Option(help="torch threads per job (default: cores / jobs at once locally, the CPUs per job on slurm/ray)")] = None,
    deterministic: Annotated[bool | None, typer.Option("--deterministic/--no-deterministic", help="deterministic torch kernels (default: on for cpu, off for cuda, where it costs speed; README)")] = None,
    sim_backend: Annotated[str, typer.Option(help="simulator backend of tasks that offer one (ManiSkill): auto, cpu or gpu")] = "cpu",
    render_backend: Annotated[str, typer.Option(help="renderer of tasks that offer one (ManiSkill): auto, none, cpu or gpu")] = "auto",
    allow_device_change: Annotated[bool, typer.Option("--allow-device-change", help="let a partial run resume on another device or sim backend (recorded in status.json)")] = False,
    eval_workers: Annotated[str, typer.Option(help="evaluation subprocesses per run: N or auto (the run's share of the cores); not part of the run id")] = "1",
    eval_oversubscribe: Annotated[bool, typer.Option("--eval-oversubscribe", help="let eval workers × concurrent runs exceed the cores")] = False,
    profile: Annotated[bool, typer.Option("--profile", help="time each part of every run: a table, and profile.json in the run folder")] = False,
    acknowledge_stop: Annotated[bool, typer.Option("--acknowledge-stop", help=ACKNOWLEDGE_HELP)] = False,
) -> None:
    """Run method(s) x task(s) x seed(s): offline pretraining, online finetuning, evaluations."""
    from harness.jobs import expand_jobs, job_states
    from harness.launch import SlurmOptions, check_launcher, launch_jobs, print_outcomes
    from harness.launch.eval_workers import parse_eval_workers
    from harness.launch.ray_launcher import check_ray_gpus
    from harness.launch.single_instance import single_instance_limits
    from harness.protocol.device_options import DeviceOptions
    from harness.records.writable import check_writable
    from harness.runner import check_resumes, preflight, resolve_device

    if seed is not None and seeds is not None:
        raise UserError("give --seed or --seeds, not both")
    seed_text = seeds if seeds is not None else str(seed if seed is not None else 0)
    specs = expand_jobs(method, task, seed_text, budget, set_ or [], obs_mode=obs_mode)
    check_launcher(launcher, workers)
    options = DeviceOptions(deterministic, sim_backend, render_backend, allow_device_change)
    options.check()
    n_eval_workers = parse_eval_workers(eval_workers)
    workers, n_eval_workers = single_instance_limits([spec.task for spec in specs], launcher, workers, n_eval_workers)
    if acknowledge_stop:
        acknowledge_stops([spec.task for spec in specs])
    if launcher == "local":
        resolve_device(device)  # slurm/ray: resolved on the node that runs the job
        check_sim_options(specs, options)
    if launcher == "ray":
        check_ray_gpus(ray_gpus, device)
    slurm = (
        SlurmOptions.load(slurm_profile, partition=slurm_partition, timeout_min=slurm_time_min, cpus_per_task=slurm_cpus, mem_gb=slurm_mem_gb, gpus_per_node=slurm_gpus)
        if launcher == "slurm"
        else None
    )
    if dataset is not None and not dataset.exists():
        raise UserError(f"--dataset {dataset}: no such file")
    if dry_run:
        from harness.console.tables import name_table

        rows = [[escape(spec.run_id), state] for spec, state in job_states(specs, results)]
        console.print(name_table(f"{len(specs)} job(s) in {results}", "run id", ("state",), rows, console.width))
        _dry_run_tasks(specs)
        return
    check_writable(results, "--results")
    if launcher == "local":
        check_resumes(specs, results, device, options)
    console.print(device_line(specs, results, launcher, workers, device, options, slurm, ray_cpus, threads_per_job), soft_wrap=True, highlight=False, markup=False)
    preflight([spec for spec, state in job_states(specs, results) if state != "done"], data_dir, dataset)
    command = "harness " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    outcomes = launch_jobs(
        specs, launcher, workers, results, data_dir, device, command=command, dataset_path=dataset, slurm=slurm, ray_address=ray_address, ray_cpus_per_job=ray_cpus,
        ray_gpus_per_job=ray_gpus, options=options, threads=threads_per_job, console=console,
        eval_workers=n_eval_workers, eval_oversubscribe=eval_oversubscribe, profile=profile,
    )  # fmt: skip
    failed = print_outcomes(console, outcomes)
    if profile:
        from harness.launch import DONE_NOW
        from harness.run_profile import print_profiles

        print_profiles(console, [o.folder for o in outcomes if o.state == DONE_NOW and o.folder])
    from harness.report.reference_context import context_lines

    for line in context_lines(outcomes):
        console.print(line, soft_wrap=True, highlight=False)
    if failed:
        raise SystemExit(1)  # some job failed; the table says which and why


def check_sim_options(specs: list, options: object) -> None:
    """Every task of the grid accepts --sim-backend/--render-backend here (one line, exit 2)."""
    from harness.registry import get_task

    for name in sorted({spec.task for spec in specs}):
        get_task(name).sim_options(options.sim_backend, options.render_backend)  # type: ignore[attr-defined]


def device_line(specs: list, results: Path, launcher: str, workers: int | None, device: str, options: object, slurm: object, ray_cpus: float, threads: int | None) -> str:
    """The run's first line: the device the jobs resolve to (and why), determinism, threads, sim backend."""
    import torch

    from harness.launch.grid import job_threads
    from harness.protocol.determinism import resolve_deterministic
    from harness.runner import resolve_device

    n_threads = job_threads(specs, results, launcher, workers, slurm, ray_cpus, threads)  # type: ignore[arg-type]
    sim = f"sim backend {options.sim_backend}"  # type: ignore[attr-defined]
    if launcher != "local":
        return f"device: --device {device}, resolved on each {launcher} node (the outcome table says which); {n_threads} torch thread(s) per job; {sim}"
    resolved = resolve_device(device)
    why = "" if device == resolved else (" (--device auto: no CUDA device here)" if resolved == "cpu" else f" (--device auto: {torch.cuda.get_device_name()})")
    mode = "deterministic" if resolve_deterministic(resolved, options.deterministic) else "not deterministic (--deterministic makes it so)"  # type: ignore[attr-defined]
    return f"device: {resolved}{why}, {mode}, {n_threads} torch thread(s) per job, {sim}"


def _dry_run_tasks(specs: list) -> None:
    """Tasks that can check their hardware without moving it (the real-robot tasks: connect, read
    and print the state) do so under `harness run --dry-run`."""
    from harness.registry import get_task

    for name in dict.fromkeys(spec.task for spec in specs):
        check = getattr(get_task(name), "dry_run", None)
        if check is not None:
            check(lambda line: console.print(line, soft_wrap=True, highlight=False))


@app.command("export")
def export_command(
    to: Annotated[Path, typer.Option(help="destination results folder (e.g. reports/reference/records)")],
    results: Annotated[Path, typer.Option(help="results folder to copy from")] = Path("results"),
    only: Annotated[str | None, typer.Option(help="only run ids starting with these prefixes, comma-separated (e.g. medium/nut_assembly)")] = None,
) -> None:
    """Copy finished runs' small records (spec, config, status, eval/train/selection CSVs, summary; no checkpoints) to another results folder."""
    from harness.records.export import export_records

    copied = export_records(results, to, [p for p in (only or "").split(",") if p] or None)
    console.print(f"exported {len(copied)} finished run(s) to {to}")


@app.command("bench")
def bench_command(
    name: Annotated[str, typer.Argument(help="benchmark name (dpp, sampler, ...)")],
    set_: Annotated[list[str] | None, typer.Option("--set", metavar="KEY=VALUE", help="benchmark argument key=value (repeatable)")] = None,
    device: Annotated[str | None, typer.Option(help="auto, cpu or cuda, for benchmarks that run a model (encoder, sampler; default auto)")] = None,
) -> None:
    """Run a registered benchmark and print its table."""
    import inspect

    from harness.registry import get_benchmark

    bench = get_benchmark(name)
    kwargs: dict[str, object] = {}
    if device is not None:
        if "device" not in inspect.signature(bench).parameters:
            raise UserError(f"bench {name}: no --device (it runs on the CPU by design); benchmarks with --device: encoder, sampler")
        from harness.runner import resolve_device

        kwargs["device"] = resolve_device(device)
    for pair in set_ or []:
        if "=" not in pair:
            raise UserError(f"--set {pair!r}: expected key=value")
        key, text = pair.split("=", 1)
        kwargs[key] = yaml.safe_load(text)
    try:
        bench(console_print=console.print, **kwargs)
    except TypeError as exc:
        raise UserError(f"bench {name}: {exc}") from None


from harness.plan.cli import plan_command  # noqa: E402
from harness.records.cli import status_command  # noqa: E402
from harness.report.cli import report_command  # noqa: E402
from harness.sweep.cli import sweep_command  # noqa: E402  (light: optuna loads only when a sweep runs)

app.command("sweep")(sweep_command)
app.command("report")(report_command)
app.command("status")(status_command)
app.command("plan")(plan_command)


def main(argv: list[str] | None = None) -> None:
    """The `harness` console script. Every failure a user causes (a bad name, an unknown option,
    a bad type) is one line on stderr with exit code 2; Ctrl-C exits 130."""
    from harness.console.usage import usage_error_line, usage_error_types, with_plain_help

    args = list(sys.argv[1:] if argv is None else argv)
    command = with_plain_help(typer.main.get_command(app))
    try:
        code = command.main(args, prog_name="harness", standalone_mode=False)
    except UserError as exc:
        err_console.print(f"error: {exc}", highlight=False, soft_wrap=True, markup=False)
        raise SystemExit(2) from None
    except (typer.Abort, KeyboardInterrupt):
        err_console.print("interrupted: finished runs are kept, partial runs resume from their last checkpoint")
        raise SystemExit(130) from None
    except usage_error_types() as exc:
        line = usage_error_line(exc, args)
        if line:
            err_console.print(line, highlight=False, soft_wrap=True, markup=False)
        raise SystemExit(getattr(exc, "exit_code", 2) or 2) from None
    if isinstance(code, int) and code:
        raise SystemExit(code)


if __name__ == "__main__":
    main()
