"""The paper's tables: Table I (RoboSuite), Table II (real robot), the ManiSkill2 numbers (the
paper's figure), the extra tasks, and Table III (the Nut Assembly ablation), with the paper's
values beside ours under --compare-paper."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from harness.report.layout import ABLATION_LABELS, ABLATION_METHODS, ABLATION_TASK, METHOD_NOTES, SuiteTable, TaskColumn, base_method, method_label, method_label_tex, method_order
from harness.report.model import Report, ReportOptions, TaskStats
from harness.report.paper_values import PaperValue, lookup
from harness.report.statistics import Estimate, mean_estimate
from harness.report.tables import Column, Note, Row, Table, escape_latex


def paper_cells_of(values: list[PaperValue] | None, table: str, metric: str, column_of: Callable[[PaperValue], str] = lambda v: v.task) -> dict[tuple[str, str], tuple[float, float | None]] | None:
    if values is None:
        return None
    return {(v.method, column_of(v)): (v.mean, v.ci) for v in lookup(values, table, metric).values()}


def suite_table(
    report: Report,
    suite: SuiteTable,
    columns: list[TaskColumn],
    methods: list[str],
    stats: TaskStats,
    opts: ReportOptions,
    paper: list[PaperValue] | None,
    section: str,
    sentence: str,
    variants: TaskStats | None = None,
) -> dict[tuple[str, str], Estimate | None]:
    cells: dict[tuple[str, str], Estimate | None] = {}
    for method in methods:
        for column in columns:
            est = stats.mean(method, column.task)
            cells[(method, column.task)] = est
            report.result(suite.key, column.task, method, "success_pct", est, n=0 if est is None else None)
    paper_cells = paper_cells_of(paper, suite.paper_label, "success_pct", lambda v: v.task + suite.paper_task_suffix) if paper is not None else None
    notes = [
        Note(
            "Success: each seed's final evaluation success_once rate (summary.json final_success_once); seeds are the runs.",
            r"Success: each seed's final evaluation success\_once rate (summary.json final\_success\_once); seeds are the runs.",
        )
    ]
    notes += variant_notes(report, suite.key, columns, methods, variants)
    for method, text in METHOD_NOTES.items():
        if method in methods and any(cells.get((method, c.task)) is not None for c in columns):
            notes.append(Note(text, escape_latex(text)))
    if paper is not None and not paper_cells:
        notes.append(Note("The paper prints no numbers for this table (a figure only); nothing to compare.", "The paper prints no numbers for this table (a figure only); nothing to compare."))
        paper_cells = None
    if paper_cells is not None:
        for (method, task), (mean, ci) in sorted(paper_cells.items()):
            if method in methods and any(c.task == task for c in columns):
                report.result(suite.key, task, method, "success_pct_paper", value=mean, versus="paper")
                if ci is not None:
                    report.rows[-1]["ci_low"], report.rows[-1]["ci_high"] = mean - ci, mean + ci
                ours = cells.get((method, task))
                if ours is not None:
                    report.result(suite.key, task, method, "success_pct_minus_paper", value=ours.value - mean, versus="paper")
    table = Table(
        key=suite.key,
        title=suite.title,
        row_header="Method",
        columns=[Column(c.task, c.label, escape_latex(c.label)) for c in columns],
        rows=[Row(m, method_label(m), method_label_tex(m)) for m in methods],
        cells=dict(cells),
        expected_n=opts.expected_seeds,
        latex_label=suite.paper_label if suite.paper_label.startswith("tab:") else "",
        caption_tex=escape_latex(suite.title),
        notes=notes,
        paper=paper_cells,
    )
    report.table(section, table, sentence)
    return cells


def variant_notes(report: Report, key: str, columns: list[TaskColumn], methods: list[str], variants: TaskStats | None) -> list[Note]:
    """One note per method:variant (a method's other deployable policy, e.g. SkillTree's distilled
    tree) with runs on the table's tasks: its mean final success beside the method's row, which
    stays the headline policy's; each value also goes to results.csv (metric success_pct_VARIANT)."""
    notes = []
    for name in sorted({m for (m, _t) in (variants.scores if variants else {})}):
        method, _, variant = name.partition(":")
        if method not in methods:
            continue
        cells = [(c, est) for c in columns if (est := variants.mean(name, c.task)) is not None]  # type: ignore[union-attr]
        for column, est in cells:
            report.result(key, column.task, method, f"success_pct_{variant}", est)
        if cells:
            md = ", ".join(f"{c.label} {est.value:.1f}" + (f" [{est.low:.1f}, {est.high:.1f}]" if est.has_ci else "") + f" (n={est.n})" for c, est in cells)
            tex = ", ".join(f"{escape_latex(c.label)} {est.value:.1f}" + (f" [{est.low:.1f}, {est.high:.1f}]" if est.has_ci else "") + f" (n={est.n})" for c, est in cells)
            label, label_tex = method_label(method), method_label_tex(method)
            notes.append(
                Note(
                    f"{label}, {variant} policy (summary.json variants; its row is the headline policy): {md}.",
                    f"{label_tex}, {escape_latex(variant)} policy (summary.json variants; its row is the headline policy): {tex}.",
                )
            )
    return notes


def rows_for(methods_found: set[str], opts: ReportOptions, base: tuple[str, ...]) -> list[str]:
    rows = [m for m in base if opts.methods is None or m in opts.methods]
    return rows + [m for m in method_order(methods_found) if m not in rows]


def ablation_label(method: str) -> str:
    """Table III's row label: the paper's, plus a `--variants` row's settings."""
    return ABLATION_LABELS[base_method(method)][0] + method_label(method)[len(method_label(base_method(method))) :]


def ablation_label_tex(method: str) -> str:
    return ABLATION_LABELS[base_method(method)][1] + method_label_tex(method)[len(method_label_tex(base_method(method))) :]


def ablation_table(report: Report, runs: pd.DataFrame, opts: ReportOptions, paper: list[PaperValue] | None) -> None:
    task_runs = runs[runs["task"] == ABLATION_TASK]
    variant_rows = [m for m in method_order(set(task_runs["method"])) if m != base_method(m) and base_method(m) in ABLATION_METHODS]
    methods = [r for m in ABLATION_METHODS if opts.methods is None or m in opts.methods for r in [m] + [v for v in variant_rows if base_method(v) == m]]
    metrics = (("success_pct", "final_success", 100.0), ("redundancy_pct", "redundancy", 100.0), ("diversity", "diversity", 1.0))
    cells: dict[tuple[str, str], Estimate | None] = {}
    out_of_range = False
    for method in methods:
        m_runs = task_runs[task_runs["method"] == method].sort_values("seed")
        for metric, column, factor in metrics:
            values = m_runs[column].to_numpy(dtype=float)
            if column == "redundancy" and np.any((values[~np.isnan(values)] < 0) | (values[~np.isnan(values)] > 1)):
                out_of_range = True
            est = mean_estimate(values, opts.reps) if len(values) else None
            est = est.scaled(factor) if est is not None else None
            cells[(method, metric)] = est
            report.result("table3_ablation_nut_assembly", ABLATION_TASK, method, metric, est, n=0 if est is None else None)
    columns = [
        Column("success_pct", "Success % ↑", r"Success \% $\uparrow$", True, 1),
        Column("redundancy_pct", "Redund. % ↓", r"Redund.\% $\downarrow$", False, 1),
        Column("diversity", "Diversity ↑", r"Diversity $\uparrow$", True, 2),
    ]
    notes = [
        Note(
            "Success: each seed's final success_once rate. Redund. % and Diversity: per run, the mean of selection.csv's `redundancy` (a fraction, shown x100) and `diversity` over the run's online-phase refresh rows (phase = online, or env_steps > 0 when there is no phase column); then mean [95% CI] over seeds.",
            r"Success: each seed's final success\_once rate. Redund.\,\% and Diversity: per run, the mean of selection.csv's \texttt{redundancy} (a fraction, shown $\times$100) and \texttt{diversity} over the run's online-phase refresh rows (phase = online, or env\_steps $>$ 0 when there is no phase column); then mean [95\% CI] over seeds.",
        ),
        Note(
            "Uniform Replay is the `dt` method (no active selection); the DT method logs the same diagnostics on its uniformly drawn windows, so its Redund./Diversity are comparable with the other rows.",
            r"Uniform Replay is the \texttt{dt} method (no active selection); the DT method logs the same diagnostics on its uniformly drawn windows, so its Redund./Diversity are comparable with the other rows.",
        ),
    ]
    if out_of_range:
        notes.append(Note("Warning: some runs log redundancy outside [0, 1]; the column assumes a fraction.", r"Warning: some runs log redundancy outside [0, 1]; the column assumes a fraction."))
    paper_cells = None
    if paper is not None:
        paper_cells = {}
        for metric, _, _ in metrics:
            for (method, _task), v in lookup(paper, "tab:ablation_nut", metric).items():
                if method in methods:
                    paper_cells[(method, metric)] = (v.mean, v.ci)
                    report.result("table3_ablation_nut_assembly", ABLATION_TASK, method, f"{metric}_paper", value=v.mean, versus="paper")
                    if v.ci is not None:
                        report.rows[-1]["ci_low"], report.rows[-1]["ci_high"] = v.mean - v.ci, v.mean + v.ci
                    ours = cells.get((method, metric))
                    if ours is not None:
                        report.result("table3_ablation_nut_assembly", ABLATION_TASK, method, f"{metric}_minus_paper", value=ours.value - v.mean, versus="paper")
    table = Table(
        key="table3_ablation_nut_assembly",
        title="Table III: ablation on Nut Assembly (nut_assembly)",
        row_header="Variant",
        columns=columns,
        rows=[Row(m, ablation_label(m), ablation_label_tex(m)) for m in methods],
        cells=cells,
        expected_n=opts.expected_seeds,
        latex_label="tab:ablation_nut",
        caption_tex=r"Ablation on \emph{Nut Assembly} (mean [95\% CI] over seeds). \emph{Diversity} and \emph{Redundancy} as logged in selection.csv by each method's sampler.",
        notes=notes,
        paper=paper_cells,
        missing_note=Note(
            "—: no finished runs for this cell (Redund. / Diversity: or no run of it logged online-phase selection.csv rows); nothing is filled in.",
            "---: no finished runs for this cell (Redund./Diversity: or no run of it logged online-phase selection.csv rows); nothing is filled in.",
        ),
    )
    report.table(
        "The paper's tables",
        table,
        "Nut Assembly ablation: final success (higher is better), redundancy of the selected windows (lower is better) and their diversity (higher is better) per E²DT variant, mean [95% CI] over seeds; bold marks the best per column.",
    )
