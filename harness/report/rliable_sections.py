"""The rliable part of the report, per task group: per-task and aggregate IQM and mean,
performance profiles, probability of improvement of E²DT over each method, sample-efficiency
curves, and env steps to reach a success threshold."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from harness.report import figures
from harness.report.layout import GROUP_TITLES, REFERENCE_METHOD, method_label, method_label_tex, task_label
from harness.report.model import Report, ReportOptions, TaskStats
from harness.report.statistics import Estimate, aggregate_estimates, first_step_reaching, iqm_curve, median_steps, performance_profile, probability_of_improvement
from harness.report.tables import Column, Note, Row, Table, TextCell, escape_latex

PROFILE_TAUS = np.linspace(0.0, 1.0, 101)


@dataclass
class GroupScores:
    group: str
    tasks: list[str]
    included: dict[str, np.ndarray]  # method -> runs x tasks (fractions), seeds common to all tasks
    excluded: dict[str, str]  # method -> why


def group_scores(group: str, tasks: list[str], scores, methods: list[str]) -> GroupScores:
    included, excluded = {}, {}
    for method in methods:
        per_task = [scores.get((method, t)) for t in tasks]
        if all(s is None for s in per_task):
            continue
        missing = [t for t, s in zip(tasks, per_task, strict=True) if s is None]
        if missing:
            excluded[method] = f"no runs on {', '.join(missing)}"
            continue
        seeds = sorted(set.intersection(*(set(s.index) for s in per_task)))
        if not seeds:
            excluded[method] = "no seed finished on every task of the group"
            continue
        included[method] = np.column_stack([s.loc[seeds].to_numpy(dtype=float) for s in per_task])
    return GroupScores(group, tasks, included, excluded)


def aggregates_section(report: Report, gs: GroupScores, stats: TaskStats, methods: list[str], opts: ReportOptions) -> None:
    key = f"aggregates_{gs.group}"
    title = f"IQM and mean final success (%), {GROUP_TITLES[gs.group]}"
    cells: dict[tuple[str, str], Estimate | TextCell | None] = {}
    agg: dict[str, tuple[Estimate, Estimate]] = {}
    rows = [m for m in methods if m in gs.included or m in gs.excluded]
    for method in rows:
        for task in gs.tasks:
            est = stats.iqm(method, task)
            cells[(method, f"iqm:{task}")] = est
            report.result(key, task, method, "iqm_success_pct", est, n=0 if est is None else None)
        if method in gs.included:
            iqm, mean = aggregate_estimates(gs.included[method] * 100, opts.reps)
            agg[method] = (iqm, mean)
            cells[(method, "agg_iqm")], cells[(method, "agg_mean")] = iqm, mean
            report.result(key, f"aggregate:{gs.group}", method, "iqm_success_pct", iqm)
            report.result(key, f"aggregate:{gs.group}", method, "mean_success_pct", mean)
        else:
            cells[(method, "agg_iqm")] = cells[(method, "agg_mean")] = None
    columns = [Column(f"iqm:{t}", f"{task_label(t)} IQM", f"{escape_latex(task_label(t))} IQM") for t in gs.tasks]
    columns += [Column("agg_iqm", "Aggregate IQM", "Aggregate IQM"), Column("agg_mean", "Aggregate mean", "Aggregate mean")]
    notes = [
        Note(
            "IQM: interquartile mean (25% trimmed mean, rliable metrics.aggregate_iqm) of the seeds' final success; aggregates over seeds x tasks, using the seeds finished on every task of the group; CIs: stratified bootstrap over seeds within each task.",
            r"IQM: interquartile mean (25\% trimmed mean, rliable) of the seeds' final success; aggregates over seeds $\times$ tasks, using the seeds finished on every task of the group; CIs: stratified bootstrap over seeds within each task.",
        )
    ]
    for method, why in sorted(gs.excluded.items()):
        notes.append(Note(f"{method_label(method)} is not aggregated: {why}.", f"{method_label_tex(method)} is not aggregated: {escape_latex(why)}."))
    table = Table(key, title, "Method", columns, [Row(m, method_label(m), method_label_tex(m)) for m in rows], cells, expected_n=opts.expected_seeds, notes=notes)
    section = "rliable statistics"
    report.table(
        section, table, f"Per-task IQM and the aggregate IQM and mean over the {GROUP_TITLES[gs.group]} tasks of each method's final success (%), with stratified-bootstrap 95% CIs over seeds."
    )
    if agg:
        ordered = [m for m in rows if m in agg]
        report.figure(
            section,
            f"aggregates_{gs.group}",
            f"Aggregate IQM and mean, {GROUP_TITLES[gs.group]}",
            f"Aggregate IQM and mean final success (%) over the {GROUP_TITLES[gs.group]} tasks ({', '.join(gs.tasks)}): bars are 95% stratified-bootstrap CIs, black ticks the point estimates.",
            figures.interval_estimates(f"Aggregate final success, {GROUP_TITLES[gs.group]} ({len(gs.tasks)} task(s))", ordered, agg, "final success rate (%)"),
        )


def profiles_section(report: Report, gs: GroupScores, methods: list[str], opts: ReportOptions) -> None:
    ordered = [m for m in methods if m in gs.included]
    if not ordered:
        return
    key = f"performance_profile_{gs.group}"
    profiles = {}
    for method in ordered:
        profile, low, high = performance_profile(gs.included[method], PROFILE_TAUS, opts.reps)
        profiles[method] = (profile, low, high)
        for tau, p, lo, hi in zip(PROFILE_TAUS, profile, low, high, strict=True):
            report.rows.append(
                {
                    "item": key,
                    "task": f"aggregate:{gs.group}",
                    "method": method,
                    "versus": "",
                    "metric": "fraction_runs_above_tau",
                    "x": round(float(tau), 4),
                    "value": p,
                    "ci_low": lo,
                    "ci_high": hi,
                    "n_seeds": gs.included[method].shape[0],
                }
            )
    report.figure(
        "rliable statistics",
        key,
        f"Performance profile, {GROUP_TITLES[gs.group]}",
        f"Performance profiles (rliable score distributions): the fraction of runs (seeds x {GROUP_TITLES[gs.group]} tasks) whose final success rate exceeds each threshold τ, with 95% stratified-bootstrap CI bands; a curve above another is better at every threshold.",
        figures.performance_profile(f"Performance profile, {GROUP_TITLES[gs.group]}", PROFILE_TAUS, profiles, ordered),
    )


def probability_of_improvement_figure(report: Report, gs: GroupScores, methods: list[str], opts: ReportOptions) -> dict[str, Estimate]:
    """P(E²DT > Y) for every other method Y aggregated on this group; its figure."""
    if REFERENCE_METHOD not in gs.included or len(gs.included) < 2:
        return {}
    estimates = {}
    for other in methods:
        if other == REFERENCE_METHOD or other not in gs.included:
            continue
        est = probability_of_improvement(gs.included[REFERENCE_METHOD], gs.included[other], opts.reps)
        estimates[other] = est
        report.result("probability_of_improvement", f"aggregate:{gs.group}", REFERENCE_METHOD, "probability_of_improvement", est, versus=other)
    ref = method_label(REFERENCE_METHOD)
    report.figure(
        "rliable statistics",
        f"probability_of_improvement_{gs.group}",
        f"Probability of improvement, {GROUP_TITLES[gs.group]}",
        f"P({ref} > Y): the probability that a random {ref} seed beats a random seed of method Y on final success, averaged over the {GROUP_TITLES[gs.group]} tasks; bars are 95% stratified-bootstrap CIs, dots the estimates; right of 0.5 favours {ref}.",
        figures.probability_of_improvement(f"P({ref} > Y), {GROUP_TITLES[gs.group]}", REFERENCE_METHOD, list(estimates), estimates),
    )
    return estimates


def probability_of_improvement_table(report: Report, per_group: dict[str, dict[str, Estimate]], methods: list[str], opts: ReportOptions) -> None:
    ref, ref_tex = method_label(REFERENCE_METHOD), method_label_tex(REFERENCE_METHOD)
    usable = {g: e for g, e in per_group.items() if e}
    if not usable:
        report.notes.append(f"Probability of improvement is not shown: no task group has finished {ref} runs and runs of another method on every task of the group.")
        return
    others = [m for m in methods if any(m in e for e in usable.values())]
    cells: dict[tuple[str, str], Estimate | TextCell | None] = {(m, g): e.get(m) for g, e in usable.items() for m in others}
    table = Table(
        "probability_of_improvement",
        f"Probability of improvement of {ref} over each method",
        "Y",
        [Column(g, GROUP_TITLES[g], escape_latex(GROUP_TITLES[g]), None, 2) for g in usable],
        [Row(m, method_label(m), method_label_tex(m)) for m in others],
        cells,
        expected_n=opts.expected_seeds,
        ci_note=False,
        notes=[
            Note(
                f"Cells: P({ref} > Y) (rliable's probability of improvement: per task the Mann-Whitney U statistic of {ref}'s seeds over Y's divided by the number of seed pairs, averaged over the group's tasks) with [low, high] its 95% stratified independent bootstrap CI; n = the smaller of the two methods' seed counts.",
                f"Cells: P({ref_tex} $>$ Y) (rliable's probability of improvement: per task the Mann-Whitney U statistic of {ref_tex}'s seeds over Y's divided by the number of seed pairs, averaged over the group's tasks) with [low, high] its 95\\% stratified independent bootstrap CI; n = the smaller of the two methods' seed counts.",
            )
        ],
    )
    report.table("rliable statistics", table, f"Probability that {ref} beats each other method on final success, per task group, with 95% CIs; 0.5 means no difference.")


def curves_section(report: Report, evals: pd.DataFrame, group: str, tasks: list[str], methods: list[str], opts: ReportOptions) -> dict[tuple[str, str], pd.DataFrame]:
    """Sample-efficiency figure of one group; returns (method, task) -> seeds x env_steps success."""
    key = f"sample_efficiency_{group}"
    panels = []
    matrices: dict[tuple[str, str], pd.DataFrame] = {}
    used_methods: set[str] = set()
    for task in tasks:
        curves = {}
        for method in methods:
            rows = evals[(evals["task"] == task) & (evals["method"] == method)]
            if rows.empty:
                continue
            wide = rows.pivot_table(index="seed", columns="env_steps", values="success_once", aggfunc="first").sort_index()
            complete = wide.dropna(axis=1, how="any")
            if complete.shape[1] < wide.shape[1]:
                report.notes.append(f"{method_label(method)} on {task}: the seeds' evaluation points differ; the curve uses the {complete.shape[1]} points every seed has.")
            if complete.shape[1] == 0:
                continue
            matrices[(method, task)] = complete
            steps = complete.columns.to_numpy(dtype=float)
            scores = complete.to_numpy(dtype=float)[:, None, :] * 100
            iqm, low, high = iqm_curve(scores, opts.reps)
            curves[method] = figures.Curve(steps, iqm, low, high, scores.shape[0])
            used_methods.add(method)
            for s, v, lo, hi in zip(steps, iqm, low, high, strict=True):
                report.rows.append(
                    {"item": key, "task": task, "method": method, "versus": "", "metric": "iqm_success_pct", "x": int(s), "value": v, "ci_low": lo, "ci_high": hi, "n_seeds": scores.shape[0]}
                )
        if curves:
            panels.append((task_label(task) if task_label(task) == task else f"{task_label(task)} ({task})", curves))
    if panels:
        ordered = [m for m in methods if m in used_methods]
        report.figure(
            "Sample efficiency",
            key,
            f"Sample efficiency, {GROUP_TITLES[group]}",
            "IQM over seeds of the evaluation success_once rate (%) at each evaluation point vs online env steps (nominal, aligned across seeds; 0 = after offline pretraining), with 95% stratified-bootstrap CI bands.",
            figures.sample_efficiency(f"Sample efficiency, {GROUP_TITLES[group]}", panels, ordered),
        )
    return matrices


def steps_to_threshold_table(report: Report, matrices: dict[tuple[str, str], pd.DataFrame], methods: list[str], tasks: list[str], opts: ReportOptions) -> None:
    key = "steps_to_threshold"
    pct = f"{opts.threshold * 100:g}%"
    cells: dict[tuple[str, str], Estimate | TextCell | None] = {}
    rows = [m for m in methods if any((m, t) in matrices for t in tasks)]
    for method in rows:
        for task in tasks:
            wide = matrices.get((method, task))
            if wide is None:
                cells[(method, task)] = None
                continue
            steps = wide.columns.to_numpy(dtype=float)
            firsts = [first_step_reaching(steps, wide.loc[seed].to_numpy(dtype=float), opts.threshold) for seed in wide.index]
            reached = sum(1 for f in firsts if not math.isinf(f))
            median = median_steps(firsts)
            n = len(firsts)
            text = f"{median:,.0f} ({reached}/{n})" if math.isfinite(median) else f"not reached ({reached}/{n})"
            cells[(method, task)] = TextCell(text, text)
            report.result(key, task, method, "median_env_steps_to_threshold", value=median, n=n, x=opts.threshold)
            report.result(key, task, method, "seeds_reaching_threshold", value=reached, n=n, x=opts.threshold)
    if not rows:
        return
    table = Table(
        key,
        f"Online env steps to reach {pct} success",
        "Method",
        [Column(t, task_label(t), escape_latex(task_label(t)), None) for t in tasks],
        [Row(m, method_label(m), method_label_tex(m)) for m in rows],
        cells,
        ci_note=False,
        notes=[
            Note(
                f"Per seed: the first evaluation (online env steps) whose success_once rate is >= {pct}; cell: the median over seeds, a seed that never reached it counting as infinitely many steps, and (k/n) = seeds that reached it / seeds. Threshold set with --threshold.",
                f"Per seed: the first evaluation (online env steps) whose success\\_once rate is $\\geq$ {escape_latex(pct)}; cell: the median over seeds, a seed that never reached it counting as infinitely many steps, and (k/n) = seeds that reached it / seeds. Threshold set with --threshold.",
            )
        ],
    )
    report.table("Sample efficiency", table, f"How many online env steps each method needs before an evaluation reaches {pct} success: the median over seeds, and how many seeds got there.")
