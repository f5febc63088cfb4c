"""`harness status`: where the runs under a results folder stand, read from their files only.

Per run: the state (done / running / failed / partial), online env steps done of the budget, the
last evaluation's success_once, the wall time, an ETA for a running run, and why a failed run
failed. A run's env steps are the furthest `env_steps` its eval.csv or train.csv records (the
summary's for a done run); its wall time the latest `wall_s` there (status.json's for a done
run; for a running one at least the time since it last started). The ETA of a running run extrapolates its online rate: (wall now - wall at the offline
evaluation) / env steps done, times the steps left; it is unknown before the first online row.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from harness.records.store import DONE, PARTIAL, RUNNING, RunFolder, RunStore

FAILED = "failed"
STATES = (DONE, RUNNING, FAILED, PARTIAL)


@dataclass(frozen=True)
class RunStatus:
    run_id: str
    method: str
    task: str
    budget: str
    seed: int
    state: str
    env_steps: int
    budget_steps: int
    success_once: float | None  # the last evaluation's; None before the first
    wall_s: float
    eta_s: float | None  # running runs with an online rate only
    reason: str


def _rows(path: Path) -> list[dict[str, str]]:
    try:
        with path.open(newline="") as handle:
            return list(csv.DictReader(handle))
    except (OSError, csv.Error):
        return []


def _number(row: dict[str, str], key: str) -> float | None:
    try:
        value = float(row.get(key) or "nan")
    except ValueError:
        return None
    return None if math.isnan(value) else value


def _since(stamp: Any) -> float:
    try:
        return max((datetime.now(UTC) - datetime.fromisoformat(str(stamp))).total_seconds(), 0.0)
    except (TypeError, ValueError):
        return 0.0


def read_run(folder: RunFolder) -> RunStatus | None:
    """The status of one run folder; None when its spec.json is unreadable."""
    spec = folder.read_json(folder.spec_file)
    if spec is None:
        return None
    status = folder.status()
    state = folder.state()
    if state == PARTIAL and status.get("state") == FAILED:
        state = FAILED
    config = folder.read_json(folder.config_file) or {}
    budget_steps = int((config.get("budget") or {}).get("online_steps", 0))
    evals, train = _rows(folder.csv("eval")), _rows(folder.csv("train"))
    rows = evals + train
    env_steps = int(max([_number(r, "env_steps_actual") or _number(r, "env_steps") or 0 for r in rows], default=0))
    wall = max([_number(r, "wall_s") or 0.0 for r in rows], default=0.0)
    if state == DONE:
        summary = folder.read_json(folder.summary_file) or {}
        env_steps = int(summary.get("env_steps", env_steps))
        wall = float(status.get("wall_s", wall))
    if state == RUNNING:  # its rows lag behind: at least the time since it last (re)started
        started = (status.get("resumed_at") or [status.get("started_at")])[-1]
        wall = max(wall, _since(started))
    success = _number(evals[-1], "success_once") if evals else None
    eta = None
    if state == RUNNING and env_steps > 0 and evals:
        online_start = _number(evals[0], "wall_s") or 0.0
        eta = (wall - online_start) / env_steps * max(budget_steps - env_steps, 0)
    return RunStatus(
        run_id=str(spec.get("run_id", folder.path.name)),
        method=str(spec.get("method", "")),
        task=str(spec.get("task", "")),
        budget=str(spec.get("budget", "")),
        seed=int(spec.get("seed", 0)),
        state=state,
        env_steps=env_steps,
        budget_steps=budget_steps,
        success_once=success,
        wall_s=wall,
        eta_s=eta,
        reason=str(status.get("reason", "")) if state in (FAILED, PARTIAL) else "",
    )


def collect(results: Path, budget: str | None = None, task: str | None = None, method: str | None = None) -> list[RunStatus]:
    """Every run under `results` that matches the filters, in run-id order."""
    runs = []
    for folder in RunStore(results).iter_folders():
        run = read_run(folder)
        if run is None or (budget and run.budget != budget) or (task and run.task != task) or (method and run.method != method):
            continue
        runs.append(run)
    return sorted(runs, key=lambda r: r.run_id)


def duration(seconds: float | None) -> str:
    """3 s, 12m05s, 3h07m; '-' when unknown."""
    if seconds is None:
        return "-"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"


def totals(runs: list[RunStatus]) -> dict[str, int]:
    counts = Counter(r.state for r in runs)
    return {state: counts.get(state, 0) for state in STATES}


def total_line(runs: list[RunStatus]) -> str:
    counts = totals(runs)
    return f"{len(runs)} run(s): " + " / ".join(f"{counts[s]} {s}" for s in STATES)


def _steps(done: int, budget: int) -> str:
    return f"{done}/{budget}"


def _success(values: list[float]) -> str:
    return f"{sum(values) / len(values):.2f}" if values else "-"


def flat_rows(runs: list[RunStatus]) -> list[list[str]]:
    """One row per run: run id, state, env steps, success, wall, ETA, reason."""
    return [
        [r.run_id, r.state, _steps(r.env_steps, r.budget_steps), _success([r.success_once] if r.success_once is not None else []), duration(r.wall_s), duration(r.eta_s), r.reason]
        for r in runs
    ]


FLAT_HEADERS = ("state", "env steps", "success", "wall", "ETA", "reason")
GROUP_HEADERS = ("runs", "done", "run", "fail", "part", "env steps", "success", "ETA")


def group_rows(runs: list[RunStatus]) -> list[list[str]]:
    """One row per budget/method/task: counts per state, env steps done/budget summed, the mean
    last success_once of the runs that have one, and the longest ETA of its running runs."""
    groups: dict[str, list[RunStatus]] = {}
    for r in runs:
        groups.setdefault(f"{r.budget}/{r.method}/{r.task}", []).append(r)
    rows = []
    for name, members in groups.items():
        counts = totals(members)
        etas = [r.eta_s for r in members if r.eta_s is not None]
        rows.append(
            [
                name,
                str(len(members)),
                *(str(counts[s]) for s in STATES),
                _steps(sum(r.env_steps for r in members), sum(r.budget_steps for r in members)),
                _success([r.success_once for r in members if r.success_once is not None]),
                duration(max(etas)) if etas else "-",
            ]
        )
    return rows


def as_json(runs: list[RunStatus]) -> dict[str, Any]:
    return {"runs": [asdict(r) for r in runs], "totals": totals(runs) | {"runs": len(runs)}}
