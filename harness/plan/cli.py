"""`harness plan`: the seeds and final-evaluation episodes a comparison needs, and their wall time.

Registered in harness/cli.py with `app.command("plan")(plan_command)`. The maths: harness/report/power.py
(the two-level model, Welch power); the grid: design.py; the inputs: records.py, arms.py,
run_cost.py.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from harness.errors import UserError, UserErrors

TABLE_ROWS = 8  # designs printed: the cheapest's neighbours among the seed counts


def _names(text: str, option: str) -> list[str]:
    """Comma-separated names; a comma inside a variant's brackets (`e2dt[H=20,eta=0.7]`) is its own."""
    parts, depth, current = [], 0, ""
    for char in text:
        depth += {"[": 1, "]": -1}.get(char, 0)
        if char == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += char
    names = list(dict.fromkeys(n.strip() for n in [*parts, current] if n.strip()))
    if not names:
        raise UserError(f"{option} {text!r}: give at least one name")
    return names


def _variant_parts(name: str) -> tuple[str, list[str]]:
    """`e2dt[a=1,b=2]` -> ("e2dt", ["a=1", "b=2"]); a plain name -> (name, [])."""
    method, _, rest = name.partition("[")
    return method, [p for p in rest[:-1].split(",") if p.strip()]


def arm_name(name: str) -> str:
    """A --method name as the plan keys it: `method`, or a `--set` variant `method[key=value,...]`
    (the report's row name) with its values type-checked and its keys sorted. UserError on a bad one."""
    from harness.method_config import parse_overrides
    from harness.plan.records import variant_name

    if "[" not in name:
        return name
    if not name.endswith("]") or not name.partition("[")[2][:-1].strip():
        raise UserError(f"--method {name!r}: a variant is method[key=value,...], e.g. e2dt[is_exponent=0.5]")
    method, pairs = _variant_parts(name)
    return variant_name(method, dict(parse_overrides(method, pairs)))


def check_arguments(methods: list[str], tasks: list[str], budget: str, effect: float, workers: int, seeds: int | None = None) -> None:
    """Every bad name or value at once, one line (UserError)."""
    from harness.protocol.budget import get_budget
    from harness.registry import get_method, get_task
    from harness.report.layout import base_method

    errors = UserErrors()
    for method in methods:
        errors.check(get_method, base_method(method))
    for task in tasks:
        errors.check(get_task, task)
    errors.check(get_budget, budget)
    if len(methods) < 2:
        errors.messages.append(f"--method {','.join(methods)}: give at least two methods (the first is the baseline the others are compared with)")
    if not (0 < effect < 1) or math.isnan(effect):
        errors.messages.append(f"--effect {effect}: give the difference in success rate to detect as a fraction in (0, 1), e.g. 0.15 for 15 points")
    if workers < 1:
        errors.messages.append(f"--workers {workers}: must be >= 1")
    if seeds is not None and not 2 <= seeds <= 1000:
        errors.messages.append(f"--seeds {seeds}: give a number of seeds from 2 (the least a t-test takes) to 1000")
    errors.raise_any()


def plan_command(
    method: Annotated[str, typer.Option(help="methods, comma-separated; the first is the baseline the others are compared with")],
    task: Annotated[str, typer.Option(help="tasks, comma-separated: one design serves them all")],
    budget: Annotated[str, typer.Option(help="budget profile of the planned runs (and of the records read): smoke, quick, medium, medium_long, paper, credibility")],
    effect: Annotated[float, typer.Option(help="difference in mean final success to detect, a fraction in (0, 1): 0.15 = 15 points")],
    workers: Annotated[int, typer.Option(help="runs at a time (harness run --workers)")] = 2,
    records: Annotated[list[Path] | None, typer.Option(help="results folders to read, in order (repeatable; default: results, then reports/*/records, reference first)")] = None,
    seeds: Annotated[int | None, typer.Option(help="also price this design: that many seeds x the budget's final-evaluation episodes (its power and wall time)")] = None,
    backtest: Annotated[bool, typer.Option("--backtest", help="also check the wall times against the runs already made: each one's wall predicted from the runs finished before it started, beside its measured wall")] = False,
) -> None:
    """Seeds x final-evaluation episodes for 80% power to detect --effect, and the wall time with --workers."""
    from harness.plan.arms import arm
    from harness.plan.design import Comparison, Design, cheapest, designs, weakest_power
    from harness.plan.machine_speed import at_speed, fit_speeds, read_records, speed_line
    from harness.plan.records import default_sources
    from harness.plan.run_cost import borrow_missing, makespan
    from harness.plan.wall_backtest import backtest_lines, wall_backtest
    from harness.protocol.budget import get_budget
    from harness.registry import get_task

    methods, tasks = _names(method, "--method"), _names(task, "--task")
    check_arguments(methods, tasks, budget, effect, workers, seeds)
    methods = list(dict.fromkeys(arm_name(m) for m in methods))
    profile = get_budget(budget)
    sources = list(records) if records else default_sources()
    # the plan's arms, and every arm of the records for the speed fit (the speed is the machine's), in one read
    found, fit_runs, budgets = read_records(sources, budget, methods, tasks)
    calibrated = {task: budgets[task] for task in tasks}  # the profile as each task calibrates it
    arms = {key: arm(*key, found[key], budget) for key in found}
    horizons = {task: b.horizon_for(task, get_task(task).default_horizon) for task, b in calibrated.items()}
    speeds = fit_speeds(fit_runs, budgets)
    _, factor = speeds.current()
    profiles = borrow_missing({key: at_speed(speeds.profiles.get(key), factor) for key in found}, horizons)
    baseline = methods[0]
    comparisons = [Comparison(t, m, baseline, arms[(m, t)].model, arms[(baseline, t)].model) for t in tasks for m in methods[1:]]

    def grid_wall_s(seeds: int, episodes: int) -> float:
        if any(p is None for p in profiles.values()):
            return math.nan
        return makespan([p.wall_s(profile, episodes) for p in profiles.values() if p is not None for _ in range(seeds)], workers)

    table = designs(comparisons, effect, profile.eval_episodes, grid_wall_s)
    best = cheapest(table)
    for line in plan_lines(methods, tasks, budget, effect, workers, arms, profiles, speed_line(speeds), table, best, profile.eval_episodes):
        typer.echo(line)
    if seeds is not None:
        episodes = profile.final_episodes
        given = Design(seeds, episodes, weakest_power(comparisons, effect, seeds, episodes), grid_wall_s(seeds, episodes))
        typer.echo(given_design_line(given, len(methods) * len(tasks), workers, budget))
    if backtest:
        for line in backtest_lines(wall_backtest(found, calibrated, horizons, fit_runs, budgets)):
            typer.echo(line)


def given_design_line(d, arms: int, workers: int, budget: str) -> str:
    """`--seeds N`: the power and wall time of N seeds x the budget's final-evaluation episodes."""
    from harness.plan.run_cost import format_duration

    wall = "wall time unknown (no run profile to time it)" if math.isnan(d.wall_s) else f"about {format_duration(d.wall_s)} with {workers} worker(s)"
    return f"--seeds {d.seeds}: {d.seeds} seeds x {d.episodes} final-evaluation episodes ({budget}'s) a run: power {100 * d.power:.0f}% for the weakest comparison, {arms * d.seeds} runs, {wall}"


def plan_lines(methods, tasks, budget, effect, workers, arms, profiles, speed, table, best, eval_episodes) -> list[str]:
    """What `harness plan` prints."""
    from harness.plan.design import MAX_EPISODES, MAX_SEEDS
    from harness.plan.run_cost import format_duration

    lines = [
        f"plan: {', '.join(methods[1:])} vs {methods[0]} on {', '.join(tasks)}, budget {budget}: {100 * effect:.1f} points of mean final success at 80% power",
        "test: Welch's two-sided t at alpha 0.05 on the seeds' final success rates, unpaired (separate trainings; a paired analysis could only gain)",
        "variance, two levels (the spread of seeds' true rates, and binomial noise over the final evaluation's episodes):",
    ]
    lines += [f"  {a.method} on {a.task}: {a.said}" for a in arms.values()]
    lines.append(speed)
    lines.append("run profile (the mean of the records' runs, each divided by its machine's speed, at the speed above; at the concurrency they ran with):")
    for (method, task), p in profiles.items():
        lines.append(
            f"  {method} on {task}: "
            + (
                "no run profile in the records (eval.csv eval_wall_s, wall_s): wall time unknown"
                if p is None
                else f"offline {format_duration(p.offline_s)}, online {format_duration(p.online_s)}, evaluation {p.eval_s_per_episode:.1f} s an episode ({p.runs} runs"
                + (f"; borrowed: none of its own, from {p.borrowed})" if p.borrowed else ")")
            )
        )
    if best is None:
        lines.append(f"no design up to {MAX_SEEDS} seeds x {MAX_EPISODES} final episodes reaches 80% power for {100 * effect:.1f} points: the between-seed spread alone is too large")
        return lines
    shown = sorted(table, key=lambda d: abs(d.seeds - best.seeds))[:TABLE_ROWS]
    lines.append(f"designs reaching 80% (for each seed count the fewest final-evaluation episodes; wall time with {workers} worker(s)):")
    lines.append(f"  {'seeds':>5}  {'final episodes':>14}  {'power':>5}  {'runs':>5}  wall time")
    runs = len(methods) * len(tasks)
    for d in sorted(shown, key=lambda d: d.seeds):
        wall = "unknown" if math.isnan(d.wall_s) else format_duration(d.wall_s)
        lines.append(f"  {d.seeds:>5}  {d.episodes:>14}  {100 * d.power:>4.0f}%  {runs * d.seeds:>5}  {wall}" + ("  <- cheapest" if d == best else ""))
    how = "the fewest seeds, then episodes (no run profile to time them)" if math.isnan(best.wall_s) else f"about {format_duration(best.wall_s)} with {workers} worker(s)"
    lines.append(f"cheapest: {best.seeds} seeds x {best.episodes} final-evaluation episodes a run ({runs * best.seeds} runs), {how}")
    setting = f"final_eval_episodes: {best.episodes}" if best.episodes != eval_episodes else f"final_eval_episodes: null (its eval_episodes, {eval_episodes})"
    lines.append(f"to run it: {setting} in budgets.yaml's {budget} (a protocol change when it differs from the records'), then " + "; ".join(run_commands(methods, tasks, budget, best.seeds, workers)))
    return lines


def run_commands(methods: list[str], tasks: list[str], budget: str, seeds: int, workers: int) -> list[str]:
    """The `harness run` commands of a design: the plain methods in one, each `--set` variant's in its own."""
    groups: dict[str, list[str]] = {}
    for name in methods:
        method, pairs = _variant_parts(name)
        groups.setdefault("".join(f" --set {pair}" for pair in pairs), []).append(method)
    return [f"harness run --method {','.join(ms)} --task {','.join(tasks)} --budget {budget} --seeds 0-{seeds - 1}{sets} --workers {workers}" for sets, ms in groups.items()]
