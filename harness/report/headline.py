"""The report's headline: per task, does E²DT beat DT? (the paper's central claim).

For every task with finished runs of `dt` and of `e2dt` (and, under `--variants`, of each e2dt
variant row), one table row: both methods' mean final success, the IQM difference E²DT − DT with
its 95% CI, P(E²DT > DT) with its 95% CI (both by the stratified independent bootstrap over the
two methods' seeds, rliable's), and a verdict in words:

- "E²DT beats DT": the CI of P(E²DT > DT) lies above 0.5;
- "DT beats E²DT": it lies below 0.5;
- "no detectable difference": the CI contains 0.5 (or there are too few seeds for a CI).

Beside the verdict, each method's online gain (online_gain.py: per run, final success_once minus
the evaluation at 0 env steps, in points; mean over seeds with its 95% bootstrap CI over runs):
how much of each method's final success the online phase added.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from harness.report.layout import base_method, method_label, method_label_tex, method_order, task_label, task_order
from harness.report.model import Report, ReportOptions
from harness.report.online_gain import gain_estimate, online_gains
from harness.report.statistics import Estimate, interval_estimates, iqm, probability_of_improvement, side_of_half
from harness.report.tables import Column, Note, Row, Table, TextCell

SECTION = "Headline: does E²DT beat DT?"
BASELINE = "dt"


def iqm_difference(scores_x: np.ndarray, scores_y: np.ndarray, reps: int) -> Estimate:
    """IQM(x) − IQM(y) over seeds (runs × 1 task each), CI by the stratified independent bootstrap."""
    n = int(min(scores_x.shape[0], scores_y.shape[0]))
    point = iqm(scores_x) - iqm(scores_y)
    if n < 2:
        return Estimate(point, math.nan, math.nan, n)
    points, intervals = interval_estimates([scores_x, scores_y], lambda x, y: np.array([iqm(x) - iqm(y)]), reps)
    return Estimate(float(points[0]), float(intervals[0, 0]), float(intervals[1, 0]), n)


def verdict(p: Estimate) -> str:
    return {None: "no detectable difference (too few seeds for a CI)", "above": "E²DT beats DT", "below": "DT beats E²DT", "contains": "no detectable difference"}[side_of_half(p)]


def interval_text(est: Estimate, decimals: int, signed: bool = False) -> str:
    """An estimate as "value [low, high]" (the value alone without a CI)."""
    fmt = f"{{:{'+' if signed else ''}.{decimals}f}}"
    text = fmt.format(est.value)
    return text + (f" [{fmt.format(est.low)}, {fmt.format(est.high)}]" if est.has_ci else "")


def _gain_cell(est: Estimate | None) -> TextCell | None:
    if est is None:
        return None
    text = interval_text(est, 1, signed=True)
    return TextCell(text, text)


def comparisons(main: pd.DataFrame) -> list[tuple[str, str]]:
    """The headline's (task, contender) pairs, in its row order: every task with runs of DT, and
    every e2dt row (`--variants`: each e2dt variant too) with runs on it."""
    contenders = [m for m in method_order(set(main["method"])) if base_method(m) == "e2dt"]
    found = set(zip(main["task"], main["method"], strict=True))
    return [(task, method) for task in task_order(set(main["task"])) if (task, BASELINE) in found for method in contenders if (task, method) in found]


def headline_section(report: Report, main: pd.DataFrame, evals: pd.DataFrame, opts: ReportOptions) -> None:
    """`evals`: the evaluations of the main-table runs (for the online gain's step-0 evaluation)."""
    gains = online_gains(main, evals)
    rows, cells = [], {}
    dt_gains: dict[str, Estimate | None] = {}  # DT's online gain per task, computed once
    for task, method in comparisons(main):
        task_runs = main[main["task"] == task]
        dt = task_runs.loc[task_runs["method"] == BASELINE, "final_success"].to_numpy(dtype=float)
        first = task not in dt_gains  # the task's first comparison: results.csv gets DT's gain after its rows
        if first:
            dt_gains[task] = gain_estimate(gains.loc[task_runs.loc[task_runs["method"] == BASELINE, "run_id"]], opts.reps)
        dt_gain = dt_gains[task]
        ours = task_runs.loc[task_runs["method"] == method, "final_success"].to_numpy(dtype=float)
        key = f"{task}/{method}"
        p = probability_of_improvement(ours.reshape(-1, 1), dt.reshape(-1, 1), opts.reps)
        diff = iqm_difference(ours.reshape(-1, 1), dt.reshape(-1, 1), opts.reps)
        report.result("headline", task, method, "probability_of_improvement", p, versus=BASELINE)
        report.result("headline", task, method, "iqm_difference", diff, versus=BASELINE)
        gain = gain_estimate(gains.loc[task_runs.loc[task_runs["method"] == method, "run_id"]], opts.reps)
        report.result("headline", task, method, "online_gain_points", gain, n=0 if gain is None else None, versus=BASELINE)
        if first:
            report.result("headline", task, BASELINE, "online_gain_points", dt_gain, n=0 if dt_gain is None else None)
        said = verdict(p)
        label = f"{task_label(task)} — {method_label(method)}"
        label_tex = f"{task_label(task)} --- {method_label_tex(method)}"
        rows.append(Row(key, label, label_tex))
        cells[(key, "seeds")] = TextCell(f"{ours.size} / {dt.size}", f"{ours.size} / {dt.size}")
        cells[(key, "means")] = TextCell(f"{100 * ours.mean():.1f} / {100 * dt.mean():.1f}", f"{100 * ours.mean():.1f} / {100 * dt.mean():.1f}")
        cells[(key, "iqm_diff")] = TextCell(interval_text(diff.scaled(100.0), 1, signed=True), interval_text(diff.scaled(100.0), 1, signed=True))
        cells[(key, "p_improvement")] = TextCell(interval_text(p, 2), interval_text(p, 2))
        cells[(key, "verdict")] = TextCell(f"**{said}**", said.replace("²", "$^{2}$"))
        cells[(key, "gain_ours")] = _gain_cell(gain)
        cells[(key, "gain_dt")] = _gain_cell(dt_gain)
    if not rows:
        report.notes.append("The headline (does E²DT beat DT?) is not shown: no task has finished runs of both e2dt and dt.")
        return
    table = Table(
        key="headline_e2dt_vs_dt",
        title="Headline: E²DT vs DT per task",
        row_header="Task — method",
        columns=[
            Column("seeds", "seeds (E²DT / DT)", "seeds", None),
            Column("means", "mean success % (E²DT / DT)", r"mean success \%", None),
            Column("iqm_diff", "IQM difference, points [95% CI]", r"IQM diff.\ [95\% CI]", None),
            Column("p_improvement", "P(E²DT > DT) [95% CI]", r"P(E$^{2}$DT $>$ DT) [95\% CI]", None),
            Column("verdict", "verdict", "verdict", None),
            Column("gain_ours", "E²DT online gain, points [95% CI]", r"E$^{2}$DT online gain [95\% CI]", None),
            Column("gain_dt", "DT online gain, points [95% CI]", r"DT online gain [95\% CI]", None),
        ],
        rows=rows,
        cells=cells,
        ci_note=False,
        notes=[
            Note(
                "Online gain: per run, its final success_once minus its evaluation at 0 env steps (after offline pretraining), in points; the mean over seeds with its 95% bootstrap CI over runs.",
                r"Online gain: per run, its final success\_once minus its evaluation at 0 env steps (after offline pretraining), in points; the mean over seeds with its 95\% bootstrap CI over runs.",
            )
        ],
        missing_note=Note("—: no run of the method has an evaluation at 0 env steps, so no online gain.", "---: no run of the method has an evaluation at 0 env steps, so no online gain."),
    )
    report.table(
        SECTION,
        table,
        "Per task, the paper's central claim tested on these records: P(E²DT > DT) is rliable's probability of improvement over the two methods' seeds (final success_once), "
        'the IQM difference is in success points; both CIs are 95% stratified independent bootstraps. The verdict says "beats" only when the CI of P(E²DT > DT) excludes 0.5. '
        "The online gains say how many success points each method's online phase added to its policy after offline pretraining.",
    )
