"""`harness plan --backtest`: how well the plan's wall times predicted the runs already made.

For each finished run of the plan's arms that has a run profile and a recorded start, its wall
time as the plan would have priced it from the runs that had finished before it started: its
arm's profile at speed 1 (machine_speed.py, fitted on those earlier runs of every arm; borrowed,
run_cost.py, where the arm had none yet) at the run's own final-evaluation episodes, times the
speed of the run's machine (or of the latest runs' machine where its own had no run yet), beside
its measured wall (summary.json `wall_s`); and, for comparison, the plain mean profile's
prediction (the plan before machine speeds). Runs with nothing finished before them have no
prediction and are left out. The total of the predictions against the total measured says how
far a plan's grid wall can be trusted; single runs scatter more, with whatever ran beside them."""

from __future__ import annotations

from dataclasses import dataclass

from harness.plan.machine_speed import fit_speeds, machine_of
from harness.plan.records import ArmRecords, PlanRun
from harness.plan.run_cost import RunProfile, borrow_missing, run_profile
from harness.protocol.budget import Budget


@dataclass(frozen=True)
class WallCheck:
    run: PlanRun
    predicted_s: float  # its arm's profile at speed 1 x its machine's speed
    speed: float  # that speed
    profile: RunProfile  # the plain mean profile (own or borrowed): its `runs` and `borrowed` say what predicted it
    profile_s: float  # the run's wall at that plain profile


def wall_backtest(
    arms: dict[tuple[str, str], ArmRecords], budgets: dict[str, Budget], horizons: dict[str, int], fit_runs: list[PlanRun] | None = None, fit_budgets: dict[str, Budget] | None = None
) -> list[WallCheck]:
    """One WallCheck per predictable run of `arms` (their profile runs), in the order they started;
    the speeds fitted on `fit_runs` (machine_speed.read_records: every arm's; default the
    plan's arms' own runs) finished before each run started."""
    runs = sorted((r for a in arms.values() for r in a.profile_runs if r.started), key=lambda r: (r.started, r.method, r.task, r.seed))
    pool = fit_runs if fit_runs is not None else [r for a in arms.values() for r in a.profile_runs]
    pool_budgets = {**budgets, **(fit_budgets or {})}
    checks = []
    for run in runs:
        before = {key: [r for r in a.profile_runs if r.finished and r.finished < run.started] for key, a in arms.items()}
        plain = borrow_missing({key: run_profile(rs) for key, rs in before.items()}, horizons)[(run.method, run.task)]
        if plain is None:
            continue
        speeds = fit_speeds([r for r in pool if r.finished and r.finished < run.started], pool_budgets)
        unit = borrow_missing({key: speeds.profiles.get(key) if rs else None for key, rs in before.items()}, horizons)[(run.method, run.task)]
        episodes = int(run.final_episodes)
        speed = speeds.of(machine_of(run))
        predicted = unit.wall_s(budgets[run.task], episodes) * speed if unit is not None else plain.wall_s(budgets[run.task], episodes)
        checks.append(WallCheck(run, predicted, speed if unit is not None else 1.0, plain, plain.wall_s(budgets[run.task], episodes)))
    return checks


def backtest_lines(checks: list[WallCheck]) -> list[str]:
    """What `--backtest` prints: a row per run, then the totals."""
    from harness.plan.run_cost import format_duration

    lines = ["backtest: each finished run's wall as predicted from the runs finished before it started, beside its measured wall:"]
    if not checks:
        return lines + ["  no run to check: none has a run profile, a recorded start and runs finished before it"]
    names = [f"{c.run.method} on {c.run.task}, seed {c.run.seed}" for c in checks]
    width = max(44, *map(len, names))
    lines.append(f"  {'run':<{width}} {'started':<16}  {'speed':>5}  {'predicted':>9}  {'measured':>8}  ratio  from")
    for c, name in zip(checks, names, strict=True):
        r = c.run
        basis = f"{c.profile.runs} run(s) " + ("borrowed" if c.profile.borrowed else "of its own")
        lines.append(f"  {name:<{width}} {r.started[:16]:<16}  {c.speed:5.2f}  {format_duration(c.predicted_s):>9}  {format_duration(r.wall_s):>8}  {r.wall_s / c.predicted_s:5.2f}  {basis}")
    predicted, measured = sum(c.predicted_s for c in checks), sum(c.run.wall_s for c in checks)
    plain = sum(c.profile_s for c in checks)
    lines.append(f"  without machine speeds (the mean profiles as recorded): predicted {format_duration(plain)}, measured / predicted {measured / plain:.2f}")
    lines.append(f"  total over {len(checks)} runs: predicted {format_duration(predicted)}, measured {format_duration(measured)}, measured / predicted {measured / predicted:.2f}")
    return lines
