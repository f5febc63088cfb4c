"""`harness plan --backtest`: how well the plan's wall times predicted the runs already made.

For each finished run of the plan's arms that has a run profile and a recorded start, its wall
time as the plan would have priced it from the runs that had finished before it started
(run_cost.py: each arm's mean profile, borrowed where the arm had none yet) at the run's own
final-evaluation episodes, scaled by the machine's pace at its start (machine_pace.py: how the
runs finished before it had done against their own predictions), beside its measured wall
(summary.json `wall_s`). Runs with nothing finished before them have no prediction and are left
out. The total of the predictions against the total measured says how far a plan's grid wall can
be trusted on that machine (printed with and without the pace); single runs scatter more, with
whatever ran beside them."""

from __future__ import annotations

from dataclasses import dataclass

from harness.plan.machine_pace import Pace, recent_pace
from harness.plan.records import ArmRecords, PlanRun
from harness.plan.run_cost import RunProfile, borrow_missing, run_profile
from harness.protocol.budget import Budget


@dataclass(frozen=True)
class WallCheck:
    run: PlanRun
    profile_s: float  # its wall at its (own or borrowed) profile, as recorded
    profile: RunProfile  # what predicted it: its `runs` and `borrowed`
    pace: Pace = Pace(1.0, 0)  # the machine's pace when it started

    @property
    def predicted_s(self) -> float:
        return self.profile_s * self.pace.factor


def wall_backtest(arms: dict[tuple[str, str], ArmRecords], budgets: dict[str, Budget], horizons: dict[str, int], pace_from: list[WallCheck] | None = None) -> list[WallCheck]:
    """One WallCheck per predictable run of `arms` (their profile runs), in the order they started;
    each one's pace from `pace_from` (machine_pace.pace_checks: every arm of the records), else
    from these checks themselves."""
    runs = sorted((r for a in arms.values() for r in a.profile_runs if r.started), key=lambda r: (r.started, r.method, r.task, r.seed))
    checks = []
    for run in runs:
        before = {key: [r for r in a.profile_runs if r.finished and r.finished < run.started] for key, a in arms.items()}
        profile = borrow_missing({key: run_profile(rs) for key, rs in before.items()}, horizons)[(run.method, run.task)]
        if profile is None:
            continue
        pace = recent_pace(checks if pace_from is None else pace_from, before=run.started)
        checks.append(WallCheck(run, profile.wall_s(budgets[run.task], int(run.final_episodes)), profile, pace))
    return checks


def backtest_lines(checks: list[WallCheck]) -> list[str]:
    """What `--backtest` prints: a row per run, then the totals."""
    from harness.plan.run_cost import format_duration

    lines = ["backtest: each finished run's wall as predicted from the runs finished before it started, beside its measured wall:"]
    if not checks:
        return lines + ["  no run to check: none has a run profile, a recorded start and runs finished before it"]
    names = [f"{c.run.method} on {c.run.task}, seed {c.run.seed}" for c in checks]
    width = max(44, *map(len, names))
    lines.append(f"  {'run':<{width}} {'started':<16}  {'pace':>4}  {'predicted':>9}  {'measured':>8}  ratio  from")
    for c, name in zip(checks, names, strict=True):
        r = c.run
        basis = f"{c.profile.runs} run(s) " + ("borrowed" if c.profile.borrowed else "of its own")
        lines.append(f"  {name:<{width}} {r.started[:16]:<16}  {c.pace.factor:4.2f}  {format_duration(c.predicted_s):>9}  {format_duration(r.wall_s):>8}  {r.wall_s / c.predicted_s:5.2f}  {basis}")
    predicted, measured = sum(c.predicted_s for c in checks), sum(c.run.wall_s for c in checks)
    unpaced = sum(c.profile_s for c in checks)
    lines.append(f"  without the pace (the profiles as recorded): predicted {format_duration(unpaced)}, measured / predicted {measured / unpaced:.2f}")
    lines.append(f"  total over {len(checks)} runs: predicted {format_duration(predicted)}, measured {format_duration(measured)}, measured / predicted {measured / predicted:.2f}")
    return lines
