"""Sensitivity of E²DT to k/N, eta, H and K, from sweep runs (ordinary run folders whose
spec.json `overrides` set one of those keys, e.g. the trials of `harness sweep`).

For each task and parameter: the runs of method `e2dt` whose overrides set the parameter
(matched on the last dotted component of the key, so `sampler.eta` counts as `eta`) are
grouped by the parameter's value; the default-variant e2dt runs join as the point at the
parameter's default value (read from their config.json) when they have one. Each point is
the mean final success (%) over the runs at that value with its stratified-bootstrap CI.
When a sweep varies several parameters at once this is a marginal view: the runs at one
value of `eta` may differ in k/N, H and K.

Parameter importances: if Optuna is installed and `results/sweeps/*.log` holds Optuna
JournalStorage studies, `optuna.importance.get_param_importances` of each single-objective
study with >= 2 complete trials (fANOVA with seed 0 when scikit-learn is installed,
otherwise PED-ANOVA; both are deterministic).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from harness.report import figures
from harness.report.layout import method_label
from harness.report.model import Entry, Report, ReportOptions
from harness.report.statistics import Estimate, mean_estimate
from harness.report.tables import Column, Note, Row, Table, TextCell, escape_latex, escape_markdown

SENSITIVITY_PARAMS: tuple[str, ...] = ("k_over_n", "eta", "H", "K")
SWEPT_METHOD = "e2dt"


def param_of(key: str) -> str | None:
    last = key.split(".")[-1]
    return last if last in SENSITIVITY_PARAMS else None


def _config_value(config: dict[str, Any], param: str) -> Any:
    if param in config:
        return config[param]
    for key, value in config.items():
        if param_of(key) == param:
            return value
        if isinstance(value, dict):
            found = _config_value(value, param)
            if found is not None:
                return found
    return None


def _number(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


@dataclass
class SensitivityData:
    # task -> param -> [(value, estimate of mean success %)]
    points: dict[str, dict[str, list[tuple[float, Estimate]]]] = field(default_factory=dict)
    defaults: dict[str, dict[str, float | None]] = field(default_factory=dict)  # task -> param -> default value
    sweep_runs: int = 0
    # task -> param -> value -> the final success (%) of each run at that value (the points' data)
    runs_at: dict[str, dict[str, dict[float, list[float]]]] = field(default_factory=dict)
    # task -> param -> value -> each run's selection diversity (records.py: the mean over its online
    # refreshes of det(S_Y)^(1/k)), for the runs at that value that logged one
    diversity_at: dict[str, dict[str, dict[float, list[float]]]] = field(default_factory=dict)


def sensitivity_points(runs: pd.DataFrame, configs: dict[str, dict[str, Any]], reps: int) -> SensitivityData:
    data = SensitivityData()
    e2dt = runs[runs["method"] == SWEPT_METHOD]
    touched = {}
    for row in e2dt.itertuples():
        overrides = json.loads(row.overrides)
        params = {param_of(k): v for k, v in overrides.items() if param_of(k) is not None}
        if params:
            touched[row.run_id] = params
    data.sweep_runs = len(touched)
    if not touched:
        return data
    for task in sorted(set(e2dt.loc[e2dt["run_id"].isin(set(touched)), "task"])):
        task_runs = e2dt[e2dt["task"] == task]
        params_here = sorted({p for rid in task_runs["run_id"] if rid in touched for p in touched[rid]}, key=SENSITIVITY_PARAMS.index)
        data.points[task] = {}
        data.defaults[task] = {}
        data.runs_at[task] = {}
        data.diversity_at[task] = {}
        for param in params_here:
            # value -> (final success %, selection diversity or None) of each run at that value
            swept: dict[float, list[tuple[float, float | None]]] = {}
            defaults: dict[float, list[tuple[float, float | None]]] = {}
            default_value = None
            for row in task_runs.itertuples():
                if row.run_id in touched and param in touched[row.run_id]:
                    value, bucket = _number(touched[row.run_id][param]), swept
                elif row.variant == "default":
                    value, bucket = _number(_config_value(configs.get(row.run_id, {}), param)), defaults
                    default_value = value if value is not None else default_value
                else:
                    continue
                if value is not None:
                    bucket.setdefault(value, []).append((float(row.final_success) * 100, _number(row.diversity)))
            # default-variant runs stand for the default value only where no sweep run set it
            # (a sweep trial at the default value with the same seed would be the same run twice)
            values = swept | {v: runs for v, runs in defaults.items() if v not in swept}
            successes = {v: [s for s, _ in values[v]] for v in sorted(values)}
            points = []
            for value, runs_at in successes.items():
                est = mean_estimate(np.array(runs_at), reps)
                if est is not None:
                    points.append((value, est))
            data.points[task][param] = points
            data.runs_at[task][param] = successes
            data.diversity_at[task][param] = {v: d for v in successes if (d := [x for _, x in values[v] if x is not None])}
            data.defaults[task][param] = default_value
    return data


@dataclass
class Importances:
    rows: list[tuple[str, str, str, float]]  # (file, study, param, importance)
    evaluator: str
    message: str  # a sentence for the index when there is nothing to show


def optuna_importances(sweeps_dir: Path) -> Importances:
    files = sorted(sweeps_dir.glob("*.log")) if sweeps_dir.is_dir() else []
    if not files:
        return Importances([], "", f"No Optuna study files ({sweeps_dir}/*.log) were found, so no parameter importances are shown.")
    try:
        import optuna
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend
    except ImportError:
        return Importances([], "", "Optuna is not installed, so parameter importances are skipped.")
    try:
        import sklearn  # noqa: F401

        evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
        name = "fANOVA (seed 0)"
    except ImportError:
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()
        name = "PED-ANOVA"
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    rows: list[tuple[str, str, str, float]] = []
    problems: list[str] = []
    for path in files:
        try:
            storage = JournalStorage(JournalFileBackend(str(path)))
            studies = sorted(storage.get_all_studies(), key=lambda s: s.study_name)
        except Exception as exc:  # noqa: BLE001 - a damaged or foreign file: say so, go on
            problems.append(f"{path.name}: {type(exc).__name__}")
            continue
        for frozen in studies:
            study = optuna.load_study(study_name=frozen.study_name, storage=storage)
            complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
            if len(study.directions) != 1 or len(complete) < 2:
                problems.append(f"{frozen.study_name}: {len(complete)} complete trial(s)" if len(study.directions) == 1 else f"{frozen.study_name}: multi-objective")
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    importances = optuna.importance.get_param_importances(study, evaluator=evaluator)
            except Exception as exc:  # noqa: BLE001 - too few or degenerate trials
                problems.append(f"{frozen.study_name}: {type(exc).__name__}: {exc}")
                continue
            rows += [(path.name, frozen.study_name, param, float(value)) for param, value in importances.items()]
    message = "" if rows else "No Optuna study gave parameter importances" + (f" ({'; '.join(problems)})." if problems else ".")
    return Importances(rows, name, message)


def sensitivity_section(report: Report, data: SensitivityData, opts: ReportOptions) -> None:
    """The report's Sensitivity section from `sensitivity_points`: a table and a figure per task, Optuna importances."""
    section = "Sensitivity"
    if data.sweep_runs == 0:
        report.notes.append(f"Sensitivity: no e2dt runs with overrides of {', '.join(SENSITIVITY_PARAMS)} were found, so there is no sensitivity section.")
    else:
        for task, params in data.points.items():
            rows = []
            cells: dict[tuple[str, str], Estimate | TextCell | None] = {}
            for param, points in params.items():
                for value, est in points:
                    row_key = f"{param}={value:g}"
                    rows.append(Row(row_key, f"{param} = {value:g}", f"{escape_latex(param)} = {value:g}"))
                    cells[(row_key, "success_pct")] = est
                    is_default = data.defaults[task].get(param) == value
                    runs_text = f"{est.n} (the default)" if is_default else str(est.n)
                    cells[(row_key, "runs")] = TextCell(runs_text, runs_text)
                    report.result(f"sensitivity_{task}", task, "e2dt", "success_pct", est, versus=param, x=value)
            table = Table(
                f"sensitivity_{task}",
                f"Sensitivity of {method_label('e2dt')} on {task}",
                "Setting",
                [Column("success_pct", "Success %", r"Success \%", None), Column("runs", "runs", "runs", None)],
                rows,
                cells,
                expected_n=None,
                notes=[
                    Note(
                        "A marginal view: runs at one value of a parameter may differ in the other swept parameters.",
                        "A marginal view: runs at one value of a parameter may differ in the other swept parameters.",
                    )
                ],
            )
            report.table(
                section,
                table,
                f"Mean final success (%) of {method_label('e2dt')} on {task} at each value of each swept parameter (k/N, eta, H, K), [95% CI] over the runs (seeds x trials) at that value, and how many runs that is; '(the default)' marks the config's default value.",
            )
            report.figure(
                section,
                f"sensitivity_{task}",
                f"Sensitivity of {method_label('e2dt')} on {task}",
                "Mean final success (%) vs each swept parameter's value, with 95% CI whiskers; the dashed line marks the default value.",
                figures.sensitivity(f"{method_label('e2dt')} sensitivity on {task}", list(params.items()), data.defaults[task]),
            )
    importances = optuna_importances(opts.results / "sweeps")
    if importances.rows:
        lines = [
            f"### Parameter importances ({importances.evaluator})",
            "",
            "| study file | study | parameter | importance |",
            "|:--|:--|:--|--:|",
        ]
        for file, study, param, value in importances.rows:
            lines.append(f"| {escape_markdown(file)} | {escape_markdown(study)} | {escape_markdown(param)} | {value:.3f} |")
            report.rows.append(
                {"item": "param_importances", "task": study, "method": "e2dt", "versus": param, "metric": "importance", "x": "", "value": value, "ci_low": math.nan, "ci_high": math.nan, "n_seeds": ""}
            )
        md = "\n".join(lines) + "\n"
        report.files["tables/param_importances.md"] = md.encode()
        report.entries.append(
            Entry(
                section,
                "Parameter importances",
                f"Optuna parameter importances ({importances.evaluator}) of each sweep study's objective; they sum to 1 per study.",
                md,
                ["tables/param_importances.md"],
            )
        )
    else:
        report.notes.append(importances.message)
