"""Beside the headline: what its records could detect, and the secondary measures.

Detectable effect: for each headline comparison (E²DT, or an e2dt variant row, vs DT on a task),
the minimum detectable effect at 80 % power (power.py) for the seeds and final-evaluation
episodes the records hold: each method's mean final success has the variance given by the
two-level bootstrap over its seeds and then their episodes (power.py,
`bootstrap_mean_variance`, `--reps` replicates, seeded), and the MDE is the difference of means
that Welch's two-sided test at α = 0.05 detects with probability 0.8. A run's success count is
its final rate times its episodes (eval.csv), so records of any age have both levels; a run
whose eval.csv has no `episodes` column makes its method's estimate seed level only (flagged).

Secondary measures: per headline task, DT's and each contender's mean final return and mean
highest stage reached (eval.csv's last row, the final evaluation's means over its episodes)
beside their success, each the mean over seeds with the report's 95 % bootstrap CI over seeds:
they can separate methods where success itself is rare.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from harness.report.headline import BASELINE, SECTION, comparisons
from harness.report.layout import method_label, method_label_tex, task_label
from harness.report.model import Report, ReportOptions
from harness.report.power import bootstrap_mean_variance, minimum_detectable_effect, two_level
from harness.report.statistics import BOOTSTRAP_SEED, mean_estimate
from harness.report.tables import Column, Note, Row, Table, TextCell

SEED_LEVEL_FLAG = "*"


def arm_variance(runs: pd.DataFrame, reps: int) -> tuple[int, float, float, float, bool]:
    """(seeds, episodes per seed, between-seed sd, squared standard error of the mean, seed level only) of one method."""
    rates = runs["final_success"].to_numpy(dtype=float)
    episodes = runs["final_episodes"].to_numpy(dtype=float)
    if rates.size < 2:
        return rates.size, float(np.nanmean(episodes)) if rates.size else math.nan, math.nan, math.nan, False
    model = two_level(rates, episodes)
    se2 = bootstrap_mean_variance(rates, None if model.seed_level else episodes, reps, np.random.default_rng(BOOTSTRAP_SEED))
    return rates.size, model.episodes, math.sqrt(model.between), se2, model.seed_level


def _row(key: str, task: str, method: str) -> Row:
    return Row(key, f"{task_label(task)} — {method_label(method)}", f"{task_label(task)} --- {method_label_tex(method)}")


def _pair(text_x: str, text_y: str) -> TextCell:
    return TextCell(f"{text_x} / {text_y}", f"{text_x} / {text_y}")


def _number(value: float, decimals: int, flag: bool = False) -> str:
    return "—" if math.isnan(value) else f"{value:.{decimals}f}" + (SEED_LEVEL_FLAG if flag else "")


def detectable_table(report: Report, main: pd.DataFrame, opts: ReportOptions) -> None:
    rows, cells, any_seed_level = [], {}, False
    for task, method in comparisons(main):
        task_runs = main[main["task"] == task]
        n_x, m_x, sd_x, se2_x, flat_x = arm_variance(task_runs[task_runs["method"] == method], opts.reps)
        n_y, m_y, sd_y, se2_y, flat_y = arm_variance(task_runs[task_runs["method"] == BASELINE], opts.reps)
        any_seed_level |= flat_x or flat_y
        mde = minimum_detectable_effect(se2_x, n_x, se2_y, n_y) if n_x >= 2 and n_y >= 2 else math.nan
        observed = task_runs.loc[task_runs["method"] == method, "final_success"].mean() - task_runs.loc[task_runs["method"] == BASELINE, "final_success"].mean()
        report.result("headline_detectable", task, method, "mde_points_80_power", value=100 * mde, n=min(n_x, n_y), versus=BASELINE)
        key = f"{task}/{method}"
        rows.append(_row(key, task, method))
        cells[(key, "seeds")] = _pair(str(n_x), str(n_y))
        cells[(key, "episodes")] = _pair(_number(m_x, 0), _number(m_y, 0))
        cells[(key, "between_sd")] = _pair(_number(100 * sd_x, 1, flat_x), _number(100 * sd_y, 1, flat_y))
        cells[(key, "observed")] = TextCell(f"{100 * observed:+.1f}", f"{100 * observed:+.1f}")
        cells[(key, "mde")] = TextCell(_number(100 * mde, 1), _number(100 * mde, 1))
    if not rows:
        return
    notes = [
        Note(
            "MDE: the smallest difference of mean final success (points) that Welch's two-sided test at α = 0.05 on the seeds' final rates detects with 80% power, for these seeds and episodes; "
            "each mean's variance by the two-level bootstrap over seeds, then their episodes (between-seed variance and binomial episode noise; reports/README.md). Unpaired: the methods' runs are separate trainings.",
            r"MDE: the smallest difference of mean final success (points) that Welch's two-sided test at $\alpha = 0.05$ on the seeds' final rates detects with 80\% power, for these seeds and episodes; "
            r"each mean's variance by the two-level bootstrap over seeds, then their episodes (between-seed variance and binomial episode noise; reports/README.md). Unpaired: the methods' runs are separate trainings.",
        ),
        Note(
            "Between-seed sd: the spread of the seeds' true success rates with the episode noise taken out (points; 0.0 when the seeds differ no more than their episodes would); `harness plan` sizes a design from the same two levels.",
            r"Between-seed sd: the spread of the seeds' true success rates with the episode noise taken out (points; 0.0 when the seeds differ no more than their episodes would); \texttt{harness plan} sizes a design from the same two levels.",
        ),
    ]
    if any_seed_level:
        notes.append(
            Note(
                f"{SEED_LEVEL_FLAG}: records without final-evaluation episode counts (eval.csv `episodes`): seed level only, the sd is that of the observed rates.",
                rf"{SEED_LEVEL_FLAG}: records without final-evaluation episode counts: seed level only, the sd is that of the observed rates.",
            )
        )
    table = Table(
        key="headline_detectable",
        title="Headline: what these records could detect",
        row_header="Task — method",
        columns=[
            Column("seeds", "seeds (E²DT / DT)", "seeds", None),
            Column("episodes", "final-eval episodes per seed (E²DT / DT)", "episodes", None),
            Column("between_sd", "between-seed sd, points (E²DT / DT)", "between-seed sd", None),
            Column("observed", "observed difference, points", "observed diff.", None),
            Column("mde", "MDE at 80% power, points", r"MDE at 80\% power", None),
        ],
        rows=rows,
        cells=cells,
        ci_note=False,
        notes=notes,
        missing_note=Note("—: fewer than 2 seeds, or no variance on either side (every episode the same outcome).", "---: fewer than 2 seeds, or no variance on either side (every episode the same outcome)."),
    )
    report.table(
        SECTION,
        table,
        "Per headline comparison, the smallest difference in mean success these records could have detected (80% power, two-sided α = 0.05): "
        'a true difference below it would often end as "no detectable difference". Seeds and the final evaluation\'s episodes both count; `harness plan` says what a design needs for a chosen effect.',
    )


SECONDARY = (
    ("success", "final_success", 100.0, 1, "success % [95% CI]", r"success \% [95\% CI]"),
    ("return", "final_return", 1.0, 1, "final return [95% CI]", r"final return [95\% CI]"),
    ("max_stage", "final_max_stage", 1.0, 2, "max stage [95% CI]", r"max stage [95\% CI]"),
)


def secondary_table(report: Report, main: pd.DataFrame, opts: ReportOptions) -> None:
    pairs = comparisons(main)
    shown = [(t, m) for t in dict.fromkeys(t for t, _ in pairs) for m in [BASELINE, *(m for task, m in pairs if task == t)]]
    if not shown:
        return
    rows, cells = [], {}
    for task, method in shown:
        runs = main[(main["task"] == task) & (main["method"] == method)]
        key = f"{task}/{method}"
        rows.append(_row(key, task, method))
        cells[(key, "seeds")] = TextCell(str(len(runs)), str(len(runs)))
        for column, source, scale, _, _, _ in SECONDARY:
            est = mean_estimate(runs[source].to_numpy(dtype=float) * scale, opts.reps)
            cells[(key, column)] = est
            if est is not None:
                report.result("headline_secondary", task, method, "success_pct" if column == "success" else f"final_{column}", est)
    table = Table(
        key="headline_secondary",
        title="Headline: secondary measures beside success",
        row_header="Task — method",
        columns=[Column("seeds", "seeds", "seeds", None)] + [Column(c, label, tex, None, decimals) for c, _, _, decimals, label, tex in SECONDARY],
        rows=rows,
        cells=cells,
        expected_n=opts.expected_seeds,
        notes=[
            Note(
                "Final return and max stage: the final evaluation's mean return and mean highest stage reached (eval.csv's last row), per run; then the mean over seeds.",
                "Final return and max stage: the final evaluation's mean return and mean highest stage reached (eval.csv's last row), per run; then the mean over seeds.",
            )
        ],
        missing_note=Note("—: the runs' eval.csv has no such column.", "---: the runs' eval.csv has no such column."),
    )
    report.table(
        SECTION,
        table,
        "Per headline task, DT and each contender: final success with the final evaluation's mean return and highest stage reached, each the mean over seeds with its 95% bootstrap CI; "
        "return and stage can separate methods where success is rare.",
    )


def detectable_sections(report: Report, main: pd.DataFrame, opts: ReportOptions) -> None:
    detectable_table(report, main, opts)
    secondary_table(report, main, opts)
