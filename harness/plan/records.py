"""What `harness plan` reads of the finished runs: per run its final success, final-evaluation
episodes and where its wall time went.

Sources are results folders tried in order (`harness plan --records`; by default `results`, then
the committed reports' records, reports/reference/records first). Per method and task of the
budget, the runs of the default variant (no `--set`; a `--set` variant is an arm of its own,
named method[key=value,...] as the report's rows are) come from the FIRST source that has at
least two of them, so the variance of one code version is never mixed with another's (records
of different reports can share run ids); the run profile from the first source with any run
that has one. Only runs recorded under today's budget fields of their task count (config.json
`budget` against the profile as the task calibrates it): runs from before a calibration are
another protocol, left out and counted. `final_eval_episodes` is the one field not compared: the
plan exists to choose it, and the two-level model already takes each run's own final-evaluation
episodes (eval.csv `episodes`) and its seconds an episode, so runs with another final evaluation
estimate the same variances and profile.

A run's profile (eval.csv and summary.json): evaluation seconds per episode (the sum of
`eval_wall_s` over the sum of `episodes`), offline seconds (the first evaluation's `wall_s`
minus its `eval_wall_s`: log loading and pretraining) and online seconds (the run's `wall_s`
minus both); records without those columns have no profile.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from harness.records.recorded_budget import field_differences
from harness.records.store import RunFolder, RunStore
from harness.report.layout import variant_row_name

PLANNED_FIELDS = {"final_eval_episodes"}  # budget fields a run may differ in and still inform the plan


@dataclass(frozen=True)
class PlanRun:
    method: str
    task: str
    seed: int
    source: Path
    final_success: float
    final_episodes: float  # NaN: eval.csv has no episodes column
    offline_s: float  # NaN: no profile
    online_s: float
    eval_s_per_episode: float
    wall_s: float = math.nan  # summary.json
    started: str = ""  # status.json: the first start (started_at, or the earliest resumed_at), ISO; "": not recorded
    finished: str = ""  # status.json finished_at
    boot: str = ""  # status.json segments[0]["boot"]: the boot id of the machine that started it; "": not recorded

    @property
    def has_profile(self) -> bool:
        return not any(math.isnan(v) for v in (self.offline_s, self.online_s, self.eval_s_per_episode))


def variant_name(method: str, overrides: dict[str, Any]) -> str:
    """A run's arm name: its method, or for a `--set` variant method[key=value,...] (the report's row name)."""
    return variant_row_name(method, overrides) if overrides else method


def default_sources(reports: Path = Path("reports")) -> list[Path]:
    """`results`, then every committed report's records under `reports` (reference first)."""
    found = sorted(p for p in reports.glob("**/records") if p.is_dir())
    return [Path("results")] + sorted(found, key=lambda p: (p != reports / "reference" / "records", str(p)))


def _run(folder: RunFolder, source: Path, method: str, task: str, seed: int) -> PlanRun | None:
    path = folder.path
    try:
        summary = json.loads((path / "summary.json").read_text())
        evals = pd.read_csv(path / "eval.csv")
    except (OSError, ValueError, pd.errors.ParserError):
        return None  # a damaged record: `harness report` names it; the plan reads what it can
    if evals.empty or "success_once" not in evals.columns:
        return None
    last = evals.iloc[-1]
    episodes = float(last["episodes"]) if "episodes" in evals.columns else math.nan
    offline = online = per_episode = math.nan
    if {"episodes", "eval_wall_s", "wall_s"} <= set(evals.columns) and "wall_s" in summary:
        eval_s = float(evals["eval_wall_s"].sum())
        offline = float(evals["wall_s"].iloc[0] - evals["eval_wall_s"].iloc[0])
        online = float(summary["wall_s"]) - offline - eval_s
        per_episode = eval_s / float(evals["episodes"].sum())
    status = folder.status()
    starts = [t for t in [status.get("started_at")] + list(status.get("resumed_at") or []) if isinstance(t, str)]
    return PlanRun(
        method,
        task,
        seed,
        source,
        float(summary.get("final_success_once", last["success_once"])),
        episodes,
        offline,
        online,
        per_episode,
        float(summary.get("wall_s", math.nan)),
        min(starts, default=""),
        str(status.get("finished_at") or ""),
        _boot(status),
    )


def _boot(status: dict[str, Any]) -> str:
    segments = status.get("segments")
    first = segments[0] if isinstance(segments, list) and segments and isinstance(segments[0], dict) else {}
    return str(first.get("boot") or "")


def read_runs(source: Path, budget: str, methods: list[str], tasks: list[str], protocols: dict[str, dict[str, Any]]) -> tuple[list[PlanRun], list[tuple[str, str]]]:
    """The finished runs of `budget` under `source` for these methods (or variants) and tasks
    that ran under today's budget fields of their task (`protocols`: task -> Budget.to_dict(),
    the profile as the task calibrates it); and (method, task) of each run recorded under other
    fields (a calibration since, an edited profile), which the plan does not use."""
    runs, other_protocol = [], []
    for folder in RunStore(source).finished():
        spec = folder.read_json(folder.spec_file) or {}
        name = variant_name(str(spec.get("method")), dict(spec.get("overrides") or {}))
        if spec.get("budget") != budget or name not in methods or spec.get("task") not in tasks:
            continue
        recorded = (folder.read_json(folder.config_file) or {}).get("budget")
        differing = {key for key, _, _ in field_differences(recorded, protocols[str(spec["task"])])} if isinstance(recorded, dict) else set()
        if differing - PLANNED_FIELDS:
            other_protocol.append((name, str(spec["task"])))
            continue
        run = _run(folder, source, name, str(spec["task"]), int(spec["seed"]))
        if run is not None:
            runs.append(run)
    return runs, other_protocol


def recorded_arms(sources: list[Path], budget: str) -> list[tuple[str, str]]:
    """Every (method or variant, task) with a finished run of `budget` under any of `sources`."""
    found = set()
    for source in (s for s in sources if s.is_dir()):
        for folder in RunStore(source).finished():
            spec = folder.read_json(folder.spec_file) or {}
            if spec.get("budget") == budget and isinstance(spec.get("task"), str):
                found.add((variant_name(str(spec.get("method")), dict(spec.get("overrides") or {})), spec["task"]))
    return sorted(found)


@dataclass(frozen=True)
class ArmRecords:
    """The runs of one method on one task the plan uses: for the variance, and for the run profile;
    and how many finished runs of the arm it left out for their other budget fields."""

    variance_runs: list[PlanRun]
    profile_runs: list[PlanRun]
    other_protocol: int = 0


def arm_records(sources: list[Path], budget: str, methods: list[str], tasks: list[str], protocols: dict[str, dict[str, Any]]) -> dict[tuple[str, str], ArmRecords]:
    """(method, task) -> its runs under today's budget fields, each part from the first source that has them."""
    read = [read_runs(s, budget, methods, tasks, protocols) for s in sources if s.is_dir()]
    per_source = [runs for runs, _ in read]
    left_out = [key for _, other in read for key in other]
    arms = {}
    for method in methods:
        for task in tasks:
            groups = [[r for r in runs if r.method == method and r.task == task] for runs in per_source]
            variance = next((g for g in groups if len(g) >= 2), [])
            profile = next((p for g in groups if (p := [r for r in g if r.has_profile])), [])
            arms[(method, task)] = ArmRecords(sorted(variance, key=lambda r: r.seed), sorted(profile, key=lambda r: r.seed), left_out.count((method, task)))
    return arms
