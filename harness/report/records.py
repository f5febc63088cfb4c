"""Finished run records -> tidy frames.

Only finished runs count (`RunStore(results).finished()`: status.json says done and
summary.json exists). Seeds are the runs: a run's score is its FINAL evaluation's
`success_once` rate (summary.json `final_success_once`), never an episode, never the maximum
over training.

Frames:
    runs        one row per run: run_id, budget, task, method, variant, seed, overrides (JSON),
                git_commit, final_success (fraction in [0, 1]), redundancy, diversity,
                selection_rows, variants (JSON {name: success_once} of the method's other
                deployable policies, summary.json `variants`, e.g. SkillTree's distilled tree),
                final_episodes, final_return, final_max_stage (eval.csv's last row: the final
                evaluation's episodes, mean return and mean highest stage; NaN where the file
                has no such column)
    evals       one row per evaluation: run_id, budget, task, method, variant, seed, env_steps,
                success_once, return (NaN where eval.csv has no return column)
    online      one row per online rollout episode (train.csv rows with phase == "online", in
                their logged order): run_id, task, method, variant, seed, episode (0, 1, ... in
                that order), env_steps, episode_return, episode_success, and the DT family's
                optional columns online_batch_share, rollout_target, eval_target, g_star (NaN
                where the file has no such column, as in records written before they existed)
    usage       one row per logged choice-usage fraction: run_id, task, method, variant, seed,
                env_steps, source (eval / train), choice, fraction
`redundancy` / `diversity`: the mean of selection.csv's columns over the run's online-phase
refresh rows (rows with phase == "online" when the file has a phase column, otherwise rows
with env_steps > 0); NaN when the run has no such rows.
`usage`: a method that picks among named discrete choices (MAPLE's primitives) logs, per
evaluation, selection.csv columns `eval_<choice>` and `train_<choice>` (fractions of the choices
made in the evaluation episodes / in training since the previous evaluation); a column counts
only when both of its pair exist.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.errors import UserError
from harness.records.store import DONE, RunFolder, RunStore
from harness.report.protocol_check import check_one_protocol_per_task

FINAL_COLUMNS = ["final_episodes", "final_return", "final_max_stage"]  # eval.csv's last row: episodes, return, max_stage (NaN where it has no such column)
RUN_COLUMNS = ["run_id", "budget", "task", "method", "variant", "seed", "overrides", "git_commit", "final_success", "redundancy", "diversity", "selection_rows", "variants", "horizon", *FINAL_COLUMNS]
EVAL_COLUMNS = ["run_id", "budget", "task", "method", "variant", "seed", "env_steps", "success_once", "return"]
ONLINE_OPTIONAL = ("online_batch_share", "rollout_target", "eval_target", "g_star")  # DT-family columns, absent from older records
ONLINE_VALUES = ["env_steps", "episode_return", "episode_success", *ONLINE_OPTIONAL]
ONLINE_COLUMNS = ["run_id", "task", "method", "variant", "seed", "episode", *ONLINE_VALUES]
CHOICE_COLUMNS = ["env_steps", "source", "choice", "fraction"]  # one run's usage rows (choice_usage)
USAGE_COLUMNS = ["run_id", "task", "method", "variant", "seed", *CHOICE_COLUMNS]
USAGE_SOURCES = ("eval", "train")


@dataclass
class Records:
    runs: pd.DataFrame
    evals: pd.DataFrame
    configs: dict[str, dict[str, Any]]  # run_id -> resolved config (config.json "config")
    skipped: list[str] = field(default_factory=list)  # "run_id: why" for unreadable records
    unfinished: list[str] = field(default_factory=list)  # "run_id: state" for folders not (yet) finished
    usage: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=USAGE_COLUMNS))
    online: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=ONLINE_COLUMNS))
    budgets: dict[str, dict[str, Any]] = field(default_factory=dict)  # run_id -> recorded budget fields (config.json "budget")

    def select(self, mask: pd.Series) -> Records:
        runs = self.runs[mask].reset_index(drop=True)
        kept = set(runs["run_id"])
        evals = self.evals[self.evals["run_id"].isin(kept)].reset_index(drop=True)
        usage = self.usage[self.usage["run_id"].isin(kept)].reset_index(drop=True)
        online = self.online[self.online["run_id"].isin(kept)].reset_index(drop=True)
        configs = {k: v for k, v in self.configs.items() if k in kept}
        budgets = {k: v for k, v in self.budgets.items() if k in kept}
        return Records(runs, evals, configs, list(self.skipped), list(self.unfinished), usage, online, budgets)


def read_selection(path: Path) -> pd.DataFrame:
    """A run's selection.csv, read once for every frame built from it (empty when there is none)."""
    if not path.exists() or path.stat().st_size == 0:
        return pd.DataFrame()
    return pd.read_csv(path)


def selection_diagnostics(frame: pd.DataFrame) -> tuple[float, float, int]:
    """(mean redundancy, mean diversity, rows used) over a selection.csv's online refresh rows."""
    if frame.empty:
        return float("nan"), float("nan"), 0
    if "phase" in frame.columns:
        rows = frame[frame["phase"].astype(str) == "online"]
    elif "env_steps" in frame.columns:
        rows = frame[pd.to_numeric(frame["env_steps"], errors="coerce") > 0]
    else:
        rows = frame
    values = []
    for column in ("redundancy", "diversity"):
        data = pd.to_numeric(rows[column], errors="coerce").dropna() if column in rows.columns else pd.Series(dtype=float)
        values.append(float(data.mean()) if len(data) else float("nan"))
    used = int(len(rows)) if any(c in rows.columns for c in ("redundancy", "diversity")) else 0
    return values[0], values[1], used


def choice_usage(frame: pd.DataFrame) -> pd.DataFrame:
    """selection.csv's `eval_<choice>` / `train_<choice>` pairs in long form: env_steps, source,
    choice, fraction (empty when the file has no such pair or no env_steps column)."""
    choices = [c.removeprefix("eval_") for c in frame.columns if c.startswith("eval_") and f"train_{c.removeprefix('eval_')}" in frame.columns]
    if not choices or "env_steps" not in frame.columns:
        return pd.DataFrame(columns=CHOICE_COLUMNS)
    parts = []
    for source in USAGE_SOURCES:
        wide = frame[["env_steps"] + [f"{source}_{c}" for c in choices]].rename(columns={f"{source}_{c}": c for c in choices})
        long = wide.melt(id_vars="env_steps", var_name="choice", value_name="fraction")
        long["source"] = source
        parts.append(long)
    usage = pd.concat(parts, ignore_index=True)
    usage["env_steps"] = pd.to_numeric(usage["env_steps"], errors="coerce")
    usage["fraction"] = pd.to_numeric(usage["fraction"], errors="coerce")
    usage = usage.dropna(subset=["env_steps", "fraction"]).astype({"env_steps": np.int64})
    return usage[CHOICE_COLUMNS]


def _load_one(folder: RunFolder, selection: pd.DataFrame) -> tuple[dict[str, Any], pd.DataFrame, dict[str, Any], dict[str, Any] | None]:
    spec = folder.read_json(folder.spec_file)
    summary = folder.read_json(folder.summary_file)
    for name, data in (("spec.json", spec), ("summary.json", summary)):
        if data is None:
            raise ValueError(f"{name} is damaged (not a JSON object): delete the folder and run it again")
    if "final_success_once" not in summary:
        raise ValueError("summary.json has no final_success_once")
    status = folder.status()
    recorded = folder.read_json(folder.config_file) or {}
    config = recorded.get("config", {})
    budget = recorded.get("budget") if isinstance(recorded.get("budget"), dict) else None
    overrides = dict(spec.get("overrides") or {})
    run_id = str(spec.get("run_id") or folder.path.name)
    variant = run_id.split("/")[3] if run_id.count("/") == 4 else ("default" if not overrides else "set")
    redundancy, diversity, rows = selection_diagnostics(selection)
    run = {
        "run_id": run_id,
        "budget": str(spec["budget"]),
        "task": str(spec["task"]),
        "method": str(spec["method"]),
        "variant": variant,
        "seed": int(spec["seed"]),
        "overrides": json.dumps(overrides, sort_keys=True, default=str),
        "git_commit": str(status.get("git_commit") or "unknown"),
        "final_success": float(summary["final_success_once"]),
        "redundancy": redundancy,
        "diversity": diversity,
        "selection_rows": rows,
        "horizon": float(recorded["horizon"]) if isinstance(recorded.get("horizon"), int | float) and not isinstance(recorded.get("horizon"), bool) else np.nan,
        "variants": json.dumps({str(k): float(v["success_once"]) for k, v in (summary.get("variants") or {}).items() if isinstance(v, dict) and "success_once" in v}, sort_keys=True),
    }
    eval_path = folder.csv("eval")
    if not eval_path.exists():
        raise ValueError("eval.csv is missing")
    evals = pd.read_csv(eval_path)
    if not {"env_steps", "success_once"} <= set(evals.columns):
        raise ValueError("eval.csv lacks env_steps or success_once")
    last = evals.iloc[-1] if len(evals) else pd.Series(dtype=float)
    for column, source in zip(FINAL_COLUMNS, ("episodes", "return", "max_stage"), strict=True):
        run[column] = float(pd.to_numeric(pd.Series([last.get(source, np.nan)]), errors="coerce").iloc[0])
    if "return" not in evals.columns:
        evals["return"] = np.nan
    evals = evals[["env_steps", "success_once", "return"]].astype({"env_steps": np.int64, "success_once": float, "return": float})
    for key in ("run_id", "budget", "task", "method", "variant", "seed"):
        evals[key] = run[key]
    return run, evals[EVAL_COLUMNS], config, budget


def _load_usage(selection: pd.DataFrame, run: dict[str, Any]) -> pd.DataFrame:
    usage = choice_usage(selection)
    for key in ("run_id", "task", "method", "variant", "seed"):
        usage[key] = run[key]
    return usage[USAGE_COLUMNS]


def online_episodes(path: Path) -> pd.DataFrame:
    """A train.csv's online rollout episodes (rows with phase == "online" that log an
    episode_return), in logged order, with ONLINE_VALUES columns (NaN for a column the file lacks);
    empty when there is no such file or row (methods with another layout)."""
    if not path.exists() or path.stat().st_size == 0:
        return pd.DataFrame(columns=["episode", *ONLINE_VALUES])
    try:
        frame = pd.read_csv(path)
    except (ValueError, pd.errors.ParserError):  # a damaged train.csv costs the online-phase numbers only, not the run
        return pd.DataFrame(columns=["episode", *ONLINE_VALUES])
    if not {"phase", "episode_return", "env_steps"} <= set(frame.columns):
        return pd.DataFrame(columns=["episode", *ONLINE_VALUES])
    rows = frame[frame["phase"].astype(str) == "online"]
    rows = rows[pd.to_numeric(rows["episode_return"], errors="coerce").notna()].reset_index(drop=True)
    out = pd.DataFrame({c: pd.to_numeric(rows[c], errors="coerce") if c in rows.columns else np.nan for c in ONLINE_VALUES}, index=rows.index, dtype=float)
    out.insert(0, "episode", np.arange(len(out), dtype=np.int64))
    return out


def _load_online(folder: RunFolder, run: dict[str, Any]) -> pd.DataFrame:
    online = online_episodes(folder.csv("train"))
    for key in ("run_id", "task", "method", "variant", "seed"):
        online[key] = run[key]
    return online[ONLINE_COLUMNS]


def unfinished_reason(folder: RunFolder, state: str) -> str:
    status = folder.status()
    if folder.damaged(folder.status_file):
        return "not finished: status.json is damaged (harness run resumes it)"
    why = f"not finished ({state}" + (f", status {status['state']}" if status.get("state") and status.get("state") != state else "") + ")"
    return why + (f": {status['reason']}" if status.get("reason") else "")


def load_records(results: Path) -> Records:
    """Every finished run under `results`, in sorted run-id order; every other folder holding a
    spec.json is listed in `skipped` (finished but unreadable) or `unfinished`, with why."""
    runs, evals, usages, onlines, configs, budgets, skipped, unfinished = [], [], [], [], {}, {}, [], []
    for folder in RunStore(results).iter_folders():
        state = folder.state()
        if state != DONE:
            unfinished.append(f"{folder.path.relative_to(results)}: {unfinished_reason(folder, state)}")
            continue
        try:
            selection = read_selection(folder.csv("selection"))
            run, run_evals, config, budget = _load_one(folder, selection)
            usage = _load_usage(selection, run)
            online = _load_online(folder, run)
        except (ValueError, KeyError, TypeError, pd.errors.ParserError) as exc:
            skipped.append(f"{folder.path.relative_to(results)}: {exc}")
            continue
        runs.append(run)
        evals.append(run_evals)
        if not usage.empty:
            usages.append(usage)
        if not online.empty:
            onlines.append(online)
        configs[run["run_id"]] = config
        if budget is not None:
            budgets[run["run_id"]] = budget
    run_frame = pd.DataFrame(runs, columns=RUN_COLUMNS).sort_values("run_id", kind="stable").reset_index(drop=True)
    eval_frame = pd.concat(evals, ignore_index=True) if evals else pd.DataFrame(columns=EVAL_COLUMNS)
    eval_frame = eval_frame.sort_values(["run_id", "env_steps"], kind="stable").reset_index(drop=True)
    usage_frame = pd.concat(usages, ignore_index=True) if usages else pd.DataFrame(columns=USAGE_COLUMNS)
    usage_frame = usage_frame.sort_values(["run_id", "env_steps", "source"], kind="stable").reset_index(drop=True)
    online_frame = pd.concat(onlines, ignore_index=True) if onlines else pd.DataFrame(columns=ONLINE_COLUMNS)
    online_frame = online_frame.sort_values(["run_id", "episode"], kind="stable").reset_index(drop=True)
    return Records(run_frame, eval_frame, configs, sorted(skipped), sorted(unfinished), usage_frame, online_frame, budgets)


def split_names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    return names or None


def filter_records(records: Records, results: Path, budget: str | None, tasks: list[str] | None, methods: list[str] | None) -> Records:
    """Keep one budget and the named tasks and methods; a name matching no run is a UserError."""
    runs = records.runs
    if runs.empty:
        raise UserError(f"no finished runs under {results} (run `harness run ...` first)")
    budgets = sorted(set(runs["budget"]))
    if budget is None:
        if len(budgets) > 1:
            raise UserError(f"runs of several budgets under {results}: pick one with --budget (valid: {', '.join(budgets)})")
        budget = budgets[0]
    elif budget not in budgets:
        raise UserError(f"--budget {budget!r}: no finished runs of that budget under {results} (valid: {', '.join(budgets)})")
    mask = runs["budget"] == budget
    for option, names, column in (("--tasks", tasks, "task"), ("--methods", methods, "method")):
        if names is None:
            continue
        found = sorted(set(runs.loc[mask, column]))
        unknown = [n for n in names if n not in found]
        if unknown:
            raise UserError(f"{option} {','.join(unknown)}: no finished {budget} runs of that {column} under {results} (valid: {', '.join(found)})")
        mask &= runs[column].isin(names)
    selected = records.select(mask)
    check_one_protocol_per_task(selected.runs, selected.budgets, budget)
    return selected
