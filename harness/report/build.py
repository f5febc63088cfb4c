"""Assemble the whole report in memory (tables, figures, results.csv, index.md), then write it.

The report is a pure function of the finished run records (and of the options and, with
--compare-paper, of reports/paper_values.yaml): nothing depends on the clock, the host or
the order files were written in. Every file is rendered before any is written; files of an
earlier report in tables/ and figures/ that this one does not produce are removed, so the
output folder holds exactly this report.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pandas as pd

from harness.errors import UserError
from harness.records.atomic_files import write_bytes_atomic
from harness.report import figures
from harness.report.choice_usage import choice_usage_section
from harness.report.detectable import detectable_sections
from harness.report.headline import headline_section
from harness.report.index_page import index_markdown
from harness.report.layout import (
    ABLATION_TASK,
    MANISKILL,
    MANISKILL_STAND_INS,
    OTHER_GROUP,
    PAPER_METHODS,
    SUITES,
    TABLE_I,
    TABLE_II,
    TABLE_II_REAL,
    SuiteTable,
    TaskColumn,
    distinct_colours,
    group_of,
    method_order,
    task_order,
    variant_row_name,
)
from harness.report.learning_verdicts import load_learning_verdicts, marking
from harness.report.model import Report, ReportOptions, TaskStats, success_scores, variant_scores
from harness.report.online_phase import online_phase_section
from harness.report.paper_claims import claims_sections
from harness.report.paper_tables import ablation_table, rows_for, suite_table
from harness.report.paper_values import default_paper_values_file, load_paper_values
from harness.report.records import Records, filter_records, load_records
from harness.report.reference_curves import load_reference_curves, reference_curves_section
from harness.report.rliable_sections import (
    aggregates_section,
    curves_section,
    group_scores,
    probability_of_improvement_figure,
    probability_of_improvement_table,
    profiles_section,
    steps_to_threshold_table,
)
from harness.report.sensitivity import sensitivity_points, sensitivity_section
from harness.report.statistics import Estimate

RESULTS_COLUMNS = ["item", "task", "method", "versus", "metric", "x", "value", "ci_low", "ci_high", "n_seeds"]
OWNED_DIRS = ("tables", "figures")
OWNED_SUFFIXES = (".md", ".tex", ".csv", ".png", ".pdf")


# --------------------------------------------------------------------------- results.csv
def _format_csv_value(value: object) -> object:
    if isinstance(value, float | np.floating):
        value = float(value)
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.10g}"
    return value


def results_csv(rows: list[dict[str, object]]) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(RESULTS_COLUMNS)
    for row in rows:
        writer.writerow([_format_csv_value(row[c]) for c in RESULTS_COLUMNS])
    return buffer.getvalue().encode()


# --------------------------------------------------------------------------- the report
def check_options(opts: ReportOptions) -> None:
    if not 0 < opts.threshold <= 1:
        raise UserError(f"--threshold {opts.threshold}: give the success rate as a fraction in (0, 1], e.g. 0.5 for 50%")
    if opts.expected_seeds < 1:
        raise UserError(f"--expected-seeds {opts.expected_seeds}: must be >= 1")
    if opts.reps < 10:
        raise UserError(f"--reps {opts.reps}: must be >= 10 bootstrap replicates")
    if not opts.results.exists():
        raise UserError(f"--results {opts.results}: no such folder")


def main_rows(runs: pd.DataFrame, variants: bool) -> pd.DataFrame:
    """The runs of the main tables: the default variant of each method, and under `--variants`
    every `--set` variant as a row of its own, named method[key=value,...]."""
    if not variants:
        return runs[runs["variant"] == "default"]
    runs = runs.copy()
    named = [m if v == "default" else variant_row_name(m, json.loads(o)) for m, v, o in zip(runs["method"], runs["variant"], runs["overrides"], strict=True)]
    runs["method"] = named
    return runs


def row_configs(records: Records) -> dict[str, list[dict]]:
    """Each report row name (method, or method[key=value,...] for a `--set` variant) -> its runs'
    resolved configs: what a learning verdict's `when` is met by (learning_verdicts.py)."""
    named = main_rows(records.runs, variants=True)
    configs: dict[str, list[dict]] = {}
    for run_id, name in zip(named["run_id"], named["method"], strict=True):
        configs.setdefault(name, []).append(records.configs.get(run_id, {}))
    return configs


def of_main_rows(frame: pd.DataFrame, main: pd.DataFrame) -> pd.DataFrame:
    """The rows of a per-run frame (evals, usage) whose run is in the main tables, with `method`
    named as there (method[key=value,...] under --variants)."""
    kept = frame[frame["run_id"].isin(set(main["run_id"]))].copy()
    kept["method"] = kept["run_id"].map(dict(zip(main["run_id"], main["method"], strict=True)))
    return kept


def paper_tables(report: Report, main: pd.DataFrame, scores: dict, stats: TaskStats, opts: ReportOptions, paper: list | None) -> None:
    """Tables I and II, Table III, the ManiSkill figure, and the tasks in none of the paper's tables."""
    section = "The paper's tables"
    variants = TaskStats(variant_scores(main), opts.reps)
    # tasks/REAL.md is now a pointer to tasks/mycobot/README.md (#29); the committed reports carry this text, so it stays
    for suite, sentence in (
        (TABLE_I, "RoboSuite: mean final success (%) over seeds per method and task, with [low, high] its 95% stratified-bootstrap CI; bold marks the best mean per task."),
        (TABLE_II, "Real-robot tasks, **sim twin** (tasks/REAL.md: a MuJoCo myCobot 280 model, not the real arm): mean final success (%) over seeds per method and task, with [low, high] its 95% stratified-bootstrap CI; bold marks the best mean per task. Beside the paper's real-arm numbers these compare a simulation with hardware."),
        (TABLE_II_REAL, "Real-robot tasks on the real myCobot 280 (`<task>_real`, tasks/REAL.md): mean final success (%) over seeds per method and task, with [low, high] its 95% stratified-bootstrap CI; bold marks the best mean per task."),
    ):
        columns = [c for c in suite.columns if opts.tasks is None or c.task in opts.tasks]
        if not columns:
            continue
        suite_methods = {m for (m, t) in scores if any(c.task == t for c in columns)}
        suite_table(report, suite, columns, rows_for(suite_methods, opts, PAPER_METHODS), stats, opts, paper, section, sentence, variants)
    if opts.tasks is None or any(t in opts.tasks for t in (ABLATION_TASK,)):
        ablation_table(report, main, opts, paper)
    columns = maniskill_columns([c for c in MANISKILL.columns if opts.tasks is None or c.task in opts.tasks], {t for (_, t) in scores})
    if columns:
        maniskill_figure(report, columns, scores, stats, opts, paper, section)
    other_tasks = sorted(t for t in set(main["task"]) if group_of(t) == OTHER_GROUP)
    if other_tasks:
        other = SuiteTable("other_tasks", OTHER_GROUP, "Other tasks: mean success (%)", "", tuple(TaskColumn(t, t) for t in other_tasks))
        other_methods = {m for (m, t) in scores if t in other_tasks}
        suite_table(
            report,
            other,
            list(other.columns),
            method_order(other_methods),
            stats,
            opts,
            None,
            section,
            "Tasks found in the records that are not in the paper's tables: mean final success (%) over seeds, with [low, high] its 95% stratified-bootstrap CI.",
            variants,
        )


def maniskill_columns(columns: list[TaskColumn], tasks_with_runs: set[str]) -> list[TaskColumn]:
    """The ManiSkill columns to show: a paper task and its stand-in (MANISKILL_STAND_INS) share the
    paper's place, so the one of the two without runs is left out when the other has runs (both
    shown when neither has)."""
    partner = {**MANISKILL_STAND_INS, **{s: p for p, s in MANISKILL_STAND_INS.items()}}
    return [c for c in columns if c.task in tasks_with_runs or partner.get(c.task) not in tasks_with_runs]


def maniskill_figure(report: Report, columns: list[TaskColumn], scores: dict, stats: TaskStats, opts: ReportOptions, paper: list | None, section: str) -> None:
    mani_methods = {m for (m, t) in scores if any(c.task == t for c in columns)}
    rows = rows_for(mani_methods, opts, PAPER_METHODS)
    cells = suite_table(
        report,
        MANISKILL,
        columns,
        rows,
        stats,
        opts,
        paper,
        section,
        "ManiSkill2 (the paper shows these only as a figure): mean final success (%) over seeds per method and task, with [low, high] its 95% stratified-bootstrap CI.",
    )
    if any(cells.values()):
        drawn = [m for m in rows if any(cells.get((m, c.task)) for c in columns)]
        report.figure(
            section,
            "maniskill_success",
            "ManiSkill2 success (the paper's figure)",
            "ManiSkill2: mean final success (%) over seeds per task and method, whiskers the 95% stratified-bootstrap CI; '—' marks a method without runs on that task, 'n=k' a bar over fewer seeds than expected.",
            figures.success_bars("ManiSkill2: final success", [(c.task, c.label) for c in columns], drawn, cells, opts.expected_seeds),
        )
    else:
        report.notes.append(f"The ManiSkill2 success figure is not drawn: no finished ManiSkill2 runs ({', '.join(c.task for c in MANISKILL.columns)}).")


def rliable_and_curves(report: Report, main: pd.DataFrame, main_evals: pd.DataFrame, scores: dict, stats: TaskStats, opts: ReportOptions) -> None:
    """Aggregates, profiles and probabilities of improvement per task group, then the sample-efficiency curves."""
    tasks_found = set(main["task"])
    all_methods = method_order(set(main["method"]))
    groups = [s.group for s in SUITES] + [OTHER_GROUP]
    poi: dict[str, dict[str, Estimate]] = {}
    for group in groups:
        tasks = task_order({t for t in tasks_found if group_of(t) == group})
        if not tasks:
            continue
        gs = group_scores(group, tasks, scores, all_methods)
        aggregates_section(report, gs, stats, all_methods, opts)
        profiles_section(report, gs, all_methods, opts)
        poi[group] = probability_of_improvement_figure(report, gs, all_methods, opts)
    probability_of_improvement_table(report, poi, all_methods, opts)
    matrices: dict[tuple[str, str], pd.DataFrame] = {}
    for group in groups:
        tasks = task_order({t for t in tasks_found if group_of(t) == group})
        if tasks:
            matrices |= curves_section(report, main_evals, group, tasks, all_methods, opts)
    steps_to_threshold_table(report, matrices, all_methods, task_order(tasks_found), opts)


def build_report(opts: ReportOptions) -> Report:
    """Every output file, rendered in memory. Raises UserError on bad options or no runs."""
    check_options(opts)
    paper = load_paper_values(opts.paper_values or default_paper_values_file(opts.out)) if opts.compare_paper else None
    curves = load_reference_curves(opts.reference_curves) if opts.reference_curves is not None else []  # a bad file fails before any record is read
    verdicts = load_learning_verdicts(opts.learning_verdicts)
    records = filter_records(load_records(opts.results), opts.results, opts.budget, opts.tasks, opts.methods)
    if records.runs.empty:
        raise UserError("no finished runs match --tasks and --methods together")
    budget = str(records.runs["budget"].iloc[0])
    report = Report(skipped=records.skipped + records.unfinished)
    main = main_rows(records.runs, opts.variants)
    main_evals = of_main_rows(records.evals, main)
    scores = success_scores(main)
    stats = TaskStats(scores, opts.reps)
    sensitivity = sensitivity_points(records.runs, records.configs, opts.reps)  # the Sensitivity section's points, and the claims'

    # rows not shown to learn: a dagger on every label, the index says why; one colour per row
    with marking(verdicts, row_configs(records)), distinct_colours(main["method"]):
        headline_section(report, main, main_evals, opts)
        detectable_sections(report, main, opts)
        paper_tables(report, main, scores, stats, opts, paper)
        if paper is not None:
            claims_sections(report, sensitivity, main, opts, paper)
        rliable_and_curves(report, main, main_evals, scores, stats, opts)
        online_phase_section(report, main, main_evals, of_main_rows(records.online, main), opts)
        choice_usage_section(report, of_main_rows(records.usage, main))
        reference_curves_section(report, main, main_evals, curves)
        sensitivity_section(report, sensitivity, opts)
        report.files["results.csv"] = results_csv(report.rows)
        report.files["index.md"] = index_markdown(report, records, opts, budget).encode()
    return report


def write_report(opts: ReportOptions) -> Report:
    """Build the report, then write it into opts.out (removing stale files this report owns)."""
    report = build_report(opts)
    for relative, data in sorted(report.files.items()):
        write_bytes_atomic(opts.out / relative, data)
    for folder in OWNED_DIRS:
        directory = opts.out / folder
        if not directory.is_dir():
            continue
        for path in sorted(directory.iterdir()):
            if path.is_file() and path.suffix in OWNED_SUFFIXES and f"{folder}/{path.name}" not in report.files:
                path.unlink()
    return report


__all__ = ["Report", "ReportOptions", "build_report", "write_report"]
