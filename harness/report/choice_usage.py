"""Choice-usage tables: how often a method that picks among named discrete choices picked each.

MAPLE logs, per evaluation, the fraction of its primitives (atomic, reach, grasp, push, release)
that the deterministic policy chose in the evaluation episodes (`eval_<choice>`) and that the
training policy chose since the previous evaluation (`train_<choice>`); records.py reads them
into `Records.usage`. Its paper reads such histograms for compositional behaviour. One table
per method that logged any: a row per (task, evaluation's env steps), a column per choice, the
cell `eval % / train %`, each the mean over the seeds that logged that row. Train shares are
"—" where no training choice was made since the previous evaluation (at 0 env steps).
"""

from __future__ import annotations

import re

import pandas as pd

from harness.report.layout import method_label, method_label_tex, method_order, task_label, task_order
from harness.report.model import Report
from harness.report.tables import Column, Note, Row, Table, TextCell, escape_latex

SECTION = "Choice usage"


def _share(values: pd.Series) -> str:
    return f"{values.mean() * 100:.0f}" if len(values) else "—"


def table_key(method: str) -> str:
    """`choice_usage_maple`, `choice_usage_maple_offline_logs_none` for the row maple[offline_logs=none]."""
    return "choice_usage_" + re.sub(r"[^A-Za-z0-9]+", "_", method).strip("_")


def usage_table(usage: pd.DataFrame, method: str, report: Report) -> Table:
    rows_of = usage[usage["method"] == method]
    choices = list(dict.fromkeys(rows_of["choice"]))
    rows, cells = [], {}
    for task in task_order(set(rows_of["task"])):
        of_task = rows_of[rows_of["task"] == task]
        for steps in sorted(set(of_task["env_steps"])):
            at = of_task[of_task["env_steps"] == steps]
            key = f"{task}@{steps}"
            seeds = sorted(set(at["seed"]))
            label = f"{task_label(task)} @ {steps:,} (n={len(seeds)})"
            rows.append(Row(key, label, escape_latex(label)))
            trained = at[at["source"] == "train"].groupby("seed")["fraction"].sum()
            train_seeds = set(trained[trained > 0].index)
            for choice in choices:
                of_choice = at[at["choice"] == choice]
                evals = of_choice[of_choice["source"] == "eval"]["fraction"]
                trains = of_choice[(of_choice["source"] == "train") & of_choice["seed"].isin(train_seeds)]["fraction"]
                text = f"{_share(evals)} / {_share(trains)}"
                cells[(key, choice)] = TextCell(text, text.replace("—", "---"))
                for source, values in (("eval", evals), ("train", trains)):
                    if len(values):
                        report.result("choice_usage", task, method, f"{source}_share_{choice}", value=float(values.mean()), n=int(len(values)), x=int(steps))
    return Table(
        table_key(method),
        f"{method_label(method)}: choice usage per evaluation (% eval / % train)",
        "Task @ env steps",
        [Column(c, c, escape_latex(c), None) for c in choices],
        rows,
        cells,
        ci_note=False,
        caption_tex=f"{method_label_tex(method)}: share of each choice (\\% in the evaluation episodes / \\% of the training choices since the previous evaluation), mean over seeds.",
        notes=[
            Note(
                "Cell: eval % / train %, the share of each choice among those the deterministic policy made in that evaluation's episodes, and among the training policy's since the previous evaluation (selection.csv `eval_<choice>` / `train_<choice>`), each the mean over the n seeds; — where no training choice preceded the evaluation.",
                r"Cell: eval \% / train \%, the share of each choice among those the deterministic policy made in that evaluation's episodes, and among the training policy's since the previous evaluation (selection.csv \texttt{eval\_<choice>} / \texttt{train\_<choice>}), each the mean over the n seeds; --- where no training choice preceded the evaluation.",
            )
        ],
    )


def choice_usage_section(report: Report, usage: pd.DataFrame) -> None:
    """One table per method in `usage` (Records.usage of the report's runs, method names as in
    the main tables)."""
    if usage.empty:
        return
    for method in method_order(set(usage["method"])):
        table = usage_table(usage, method, report)
        report.table(SECTION, table, f"Which of its choices {method_label(method)} made, per task and evaluation: MAPLE's compositional-behaviour check.")
