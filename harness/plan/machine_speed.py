"""How fast each machine ran the recorded runs, so that the plan prices a run at the speed of the
machine that will make it.

A run profile averaged over every recorded run mixes machines: the runs of this project were made
on VMs that differ by 2-3x from one session to the next. So the plan models a run's wall as
two factors: its arm's profile at speed 1 times its machine's speed,

    wall(run) = speed[machine(run)] x (offline + online + seconds an episode x episodes)(arm(run))

fitted to every finished run of the budget in the records (every arm, not only the plan's: the
speed is the machine's) by alternating the two means: each arm's profile is the mean of its runs'
parts divided by their machine's speed; each machine's speed the geometric mean over its runs of
measured wall / its arm's profile, over the arms it shares with another machine (only those tell
a machine's speed from its arms'); the earliest machine's speed is 1. A machine that shares no arm
with another takes the speed of the machine before it.

A run's machine: status.json's boot id (`segments[0]["boot"]`, /proc/sys/kernel/random/boot_id,
recorded since 2026-12-24), else the UTC day it started, a proxy (this project's machines change
between sessions, and a session mostly falls within a day; one machine's runs on two days count
as two machines that happen to run at one speed). The plan prices at this machine's speed when the
records hold runs of its boot, else at the speed of the machine of the latest finished run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.plan.records import ArmRecords, PlanRun
from harness.plan.run_cost import RunProfile
from harness.protocol.budget import Budget
from harness.records.device_segments import boot_id as this_boot

ROUNDS = 50  # alternations of the two means; they settle to 1e-6 in well under this on the records here


def machine_of(run: PlanRun) -> str:
    """`boot <id>` of the run's first segment, else `day <YYYY-MM-DD>` it started, else "" (not recorded)."""
    if run.boot:
        return f"boot {run.boot}"
    return f"day {run.started[:10]}" if run.started else ""


@dataclass(frozen=True)
class MachineSpeeds:
    speed: dict[str, float]  # machine -> its speed (wall multiplier; the earliest machine's 1.0)
    runs: dict[str, int]  # machine -> the runs it is fitted on
    latest: str  # the machine of the latest finished run ("" with no timed run)
    profiles: dict[tuple[str, str], RunProfile]  # (method, task) -> its profile at speed 1

    def of(self, machine: str) -> float:
        """The speed of `machine`, or of the latest runs' machine where it has no run (1.0 with none)."""
        return self.speed.get(machine, self.speed.get(self.latest, 1.0))

    def current(self, boot: str | None = None) -> tuple[str, float]:
        """The machine the plan prices at: this boot's (default: this machine's) where the records
        hold its runs, else the latest runs'."""
        here = f"boot {this_boot() if boot is None else boot}"
        return (here, self.speed[here]) if here in self.speed else (self.latest, self.of(self.latest))


def _parts(run: PlanRun) -> np.ndarray:
    return np.array([run.offline_s, run.online_s, run.eval_s_per_episode])


def _profile(parts: list[np.ndarray], runs: int) -> RunProfile:
    mean = np.mean(parts, axis=0)
    return RunProfile(float(mean[0]), float(mean[1]), float(mean[2]), runs)


def fit_speeds(runs: list[PlanRun], budgets: dict[str, Budget]) -> MachineSpeeds:
    """The two-factor fit (module docstring) of the runs that have a profile and a wall; `budgets`:
    task -> its profile as it calibrates it (each run's episodes: the earlier evaluations' + its final)."""
    kept = [r for r in runs if r.has_profile and math.isfinite(r.wall_s) and r.wall_s > 0 and r.task in budgets]
    if not kept:
        return MachineSpeeds({}, {}, "", {})
    on = [(r, machine_of(r)) for r in kept]  # each kept run with its machine
    arms = sorted({(r.method, r.task) for r in kept})
    by_arm = {a: [(r, m) for r, m in on if (r.method, r.task) == a] for a in arms}
    machines = sorted({m for _, m in on}, key=lambda m: min(r.started for r, rm in on if rm == m))
    by_machine = {m: [r for r, rm in on if rm == m] for m in machines}
    speed = dict.fromkeys(machines, 1.0)

    def unit_profiles() -> dict[tuple[str, str], RunProfile]:
        return {a: _profile([_parts(r) / speed[m] for r, m in rms], len(rms)) for a, rms in by_arm.items()}

    # a machine's speed is read off the arms it shares with another machine; one that shares none
    # takes the speed of the machine before it (its runs then stand for their arms' profiles)
    linking = {a for a, rms in by_arm.items() if len({m for _, m in rms}) > 1}
    profiles = unit_profiles()
    for _ in range(ROUNDS if linking else 0):
        for i, m in enumerate(machines):
            logs = [math.log(r.wall_s / profiles[(r.method, r.task)].wall_s(budgets[r.task], int(r.final_episodes))) for r in by_machine[m] if (r.method, r.task) in linking]
            speed[m] = math.exp(sum(logs) / len(logs)) if logs else (speed[machines[i - 1]] if i else 1.0)
        anchor = speed[machines[0]]
        speed = {m: v / anchor for m, v in speed.items()}
        profiles = unit_profiles()
    timed = [(r, m) for r, m in on if r.finished]
    latest = max(timed, key=lambda rm: rm[0].finished)[1] if timed else machines[-1]
    return MachineSpeeds(speed, {m: len(rs) for m, rs in by_machine.items()}, latest, profiles)


def at_speed(profile: RunProfile | None, factor: float) -> RunProfile | None:
    """`profile`'s three parts times `factor` (its runs and where it was borrowed from kept)."""
    if profile is None:
        return None
    return RunProfile(profile.offline_s * factor, profile.online_s * factor, profile.eval_s_per_episode * factor, profile.runs, profile.borrowed)


def speed_line(speeds: MachineSpeeds, boot: str | None = None) -> str:
    """What the plan says about the speed it prices at."""
    if not speeds.speed:
        return "machine speed: no timed run in the records: wall times at the profiles as recorded"
    boot = this_boot() if boot is None else boot
    machine, factor = speeds.current(boot)
    if len(speeds.speed) == 1:
        return f"machine speed: the records' runs are of one machine ({machine or 'not recorded'}, {speeds.runs.get(machine, 0)} runs): wall times at its speed"
    where = f"this machine's speed ({machine})" if machine == f"boot {boot}" else f"the speed of the latest runs' machine ({machine}; this one made none of the records' runs)"
    others = ", ".join(f"{m} {v:.2f} ({speeds.runs[m]} runs)" for m, v in speeds.speed.items())
    return f"machine speed: wall times at {where}, {factor:.2f} x the records' first machine's; the records' machines: {others}"


def read_records(sources: list[Path], budget: str, methods: list[str], tasks: list[str]) -> tuple[dict[tuple[str, str], ArmRecords], list[PlanRun], dict[str, Budget]]:
    """One read of the records for the plan and its speed fit: the plan's arms (records.arm_records,
    in methods x tasks order); every recorded arm's profile runs (each arm from one source, only
    runs under today's budget fields) on a task this harness knows, what the speeds are fitted on;
    and each of those tasks' profile as it calibrates it."""
    from harness.plan.records import arm_records, recorded_arms
    from harness.protocol.budget import get_budget
    from harness.registry import get_task, task_names

    known = set(task_names())
    recorded = [(m, t) for m, t in recorded_arms(sources, budget) if t in known]
    all_methods = list(dict.fromkeys([*methods, *(m for m, _ in recorded)]))
    all_tasks = list(dict.fromkeys([*tasks, *(t for _, t in recorded)]))
    budgets = {t: get_budget(budget, get_task(t)) for t in all_tasks}
    found = arm_records(sources, budget, all_methods, all_tasks, {t: b.to_dict() for t, b in budgets.items()})
    plan = {(m, t): found[(m, t)] for m in methods for t in tasks}
    return plan, [r for key in recorded for r in found[key].profile_runs], budgets
