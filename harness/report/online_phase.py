"""The online phase of the DT family (dt, e2dt, its ablations, relo): what its rollouts did.

The DT's online episodes are rolled out by its stochastic rollout policy (return target
`rollout_target`), its evaluations by the deterministic evaluation policy (`eval_target`); the
two can differ a lot, and a run's final success says nothing about why. Per (task, method), over
the finished runs (records.py: `evals` and `online`, train.csv's phase "online" rows in order):

- **exploration gap**: per run, the mean return and success of its first 5 online rollout
  episodes (fewer if it has fewer) against its evaluation at 0 env steps (the policy the
  rollouts start from); the ratio first-5 return / step-0 return per run (only where the step-0
  return is > 0), then the mean over seeds with its 95% bootstrap CI;
- **online batch share**: per run, the mean of train.csv's `online_batch_share` (the fraction
  of each episode's update batches' windows that came from online episodes) over the online
  rows that log it, then the mean over seeds; "—" for records written before the column;
- **return targets**: the mean over seeds of each run's mean `rollout_target`, `eval_target`,
  `g_star`; "—" where absent;
- **online gain**: online_gain.py (final success_once minus step-0 success_once, points).

Per-seed values: tables/online_phase_seeds.csv. The figure draws, per task and method, the mean
over seeds of the evaluation return at each evaluation point (solid) and of the online rollout
returns binned into the intervals between evaluation points (dashed, at each interval's middle).
Other methods' train.csv rows mean other things (HER's shaped reward, MAPLE's primitives), so
they are left out here.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pandas as pd

from harness.report import figures
from harness.report.layout import is_dt_family, method_label, method_label_tex, method_order, task_label, task_order
from harness.report.model import Report, ReportOptions
from harness.report.online_gain import online_gains, step0_evaluations
from harness.report.statistics import Estimate, mean_estimate
from harness.report.tables import Column, Note, Row, Table, TextCell

SECTION = "Online phase"
FIRST_EPISODES = 5
SEEDS_FILE = "tables/online_phase_seeds.csv"
TARGETS = ("rollout_target", "eval_target", "g_star")
SEED_COLUMNS = [
    "task",
    "method",
    "seed",
    "step0_return",
    "step0_success",
    "first_episodes",
    "first_return",
    "first_success",
    "exploration_ratio",
    "online_episodes",
    "online_batch_share",
    "share_rows",
    *TARGETS,
    "final_success",
    "online_gain_points",
]


def _mean(values: pd.Series) -> float:
    values = pd.to_numeric(values, errors="coerce").dropna()
    return float(values.mean()) if len(values) else math.nan


def per_seed(runs: pd.DataFrame, evals: pd.DataFrame, online: pd.DataFrame) -> pd.DataFrame:
    """One row per run (SEED_COLUMNS): its step-0 evaluation, its first FIRST_EPISODES online
    episodes, the ratio of their returns, its online batch share and return targets, its gain."""
    step0 = step0_evaluations(evals)
    gains = online_gains(runs, evals)
    by_run = {run_id: rows for run_id, rows in online.groupby("run_id", sort=False)}
    out = []
    for run in runs.itertuples(index=False):
        rows = by_run.get(run.run_id, online.iloc[0:0]).sort_values("episode", kind="stable")
        first = rows.head(FIRST_EPISODES)
        step0_return = float(step0.at[run.run_id, "return"]) if run.run_id in step0.index else math.nan
        step0_success = float(step0.at[run.run_id, "success_once"]) if run.run_id in step0.index else math.nan
        first_return = _mean(first["episode_return"])
        share = pd.to_numeric(rows["online_batch_share"], errors="coerce").dropna()
        out.append(
            {
                "task": run.task,
                "method": run.method,
                "seed": int(run.seed),
                "step0_return": step0_return,
                "step0_success": step0_success,
                "first_episodes": int(len(first)),
                "first_return": first_return,
                "first_success": _mean(first["episode_success"]),
                "exploration_ratio": first_return / step0_return if step0_return > 0 and not math.isnan(first_return) else math.nan,
                "online_episodes": int(len(rows)),
                "online_batch_share": float(share.mean()) if len(share) else math.nan,
                "share_rows": int(len(share)),
                **{target: _mean(rows[target]) for target in TARGETS},
                "final_success": float(run.final_success),
                "online_gain_points": float(gains.at[run.run_id]) * 100.0,
            }
        )
    return pd.DataFrame(out, columns=SEED_COLUMNS)


def _csv_value(value: object) -> object:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.10g}"
    return value


def seeds_csv(seeds: pd.DataFrame) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(SEED_COLUMNS)
    for row in seeds.itertuples(index=False):
        writer.writerow([_csv_value(v) for v in row])
    return buffer.getvalue().encode()


def _pair(a: float, b: float, decimals: tuple[int, int]) -> str:
    """`a / b`, each "—" when NaN."""
    return " / ".join("—" if math.isnan(v) else f"{v:.{d}f}" for v, d in zip((a, b), decimals, strict=True))


def _text(md: str) -> TextCell:
    return TextCell(md, md.replace("—", "---").replace("%", r"\%"))


def _record(report: Report, task: str, method: str, metric: str, est: Estimate | None) -> None:
    report.result("online_phase", task, method, metric, est, n=0 if est is None else None)


def online_table(report: Report, seeds: pd.DataFrame, opts: ReportOptions) -> Table:
    rows, cells = [], {}
    for task in task_order(set(seeds["task"])):
        for method in method_order(set(seeds.loc[seeds["task"] == task, "method"])):
            of = seeds[(seeds["task"] == task) & (seeds["method"] == method)]
            key = f"{task}/{method}"
            rows.append(Row(key, f"{task_label(task)} — {method_label(method)}", f"{task_label(task)} --- {method_label_tex(method)}"))
            step0_return, step0_success = _mean(of["step0_return"]), _mean(of["step0_success"]) * 100
            first_return, first_success = _mean(of["first_return"]), _mean(of["first_success"]) * 100
            cells[(key, "seeds")] = TextCell(str(len(of)), str(len(of)))
            cells[(key, "step0")] = _text(_pair(step0_return, step0_success, (1, 1)))
            cells[(key, "first")] = _text(_pair(first_return, first_success, (1, 1)))
            ratio = mean_estimate(of["exploration_ratio"].dropna().to_numpy(dtype=float), opts.reps)
            share = mean_estimate(of["online_batch_share"].dropna().to_numpy(dtype=float) * 100, opts.reps)
            gain = mean_estimate(of["online_gain_points"].dropna().to_numpy(dtype=float), opts.reps)
            cells[(key, "ratio")], cells[(key, "share")], cells[(key, "gain")] = ratio, share, gain
            targets = [_mean(of[t]) for t in TARGETS]
            cells[(key, "targets")] = _text(" / ".join("—" if math.isnan(v) else f"{v:.1f}" for v in targets))
            for metric, value, n in (
                ("step0_return", step0_return, of["step0_return"].notna().sum()),
                ("step0_success_pct", step0_success, of["step0_success"].notna().sum()),
                ("first_rollouts_return", first_return, of["first_return"].notna().sum()),
                ("first_rollouts_success_pct", first_success, of["first_success"].notna().sum()),
                *((t, v, of[t].notna().sum()) for t, v in zip(TARGETS, targets, strict=True)),
            ):
                report.result("online_phase", task, method, metric, value=value, n=int(n))
            _record(report, task, method, "exploration_return_ratio", ratio)
            _record(report, task, method, "online_batch_share_pct", share)
            _record(report, task, method, "online_gain_points", gain)
    return Table(
        "online_phase",
        "Online phase: exploration gap, online batch share, online gain",
        "Task — method",
        [
            Column("seeds", "seeds", "seeds", None),
            Column("step0", "step-0 eval: return / success %", r"step-0 eval: return / success \%", None),
            Column("first", f"first {FIRST_EPISODES} rollouts: return / success %", f"first {FIRST_EPISODES} rollouts: return / success \\%", None),
            Column("ratio", "rollout / eval return ratio [95% CI]", r"rollout / eval return [95\% CI]", None, 2),
            Column("share", "online batch share % [95% CI]", r"online batch share \% [95\% CI]", None),
            Column("targets", "return targets: rollout / eval / g*", r"return targets: rollout / eval / $g^{*}$", None),
            Column("gain", "online gain, points [95% CI]", r"online gain, points [95\% CI]", None),
        ],
        rows,
        cells,
        expected_n=opts.expected_seeds,
        notes=[
            Note(
                f"step-0 eval: the evaluation at 0 env steps (after offline pretraining; eval.csv return, success_once %); first {FIRST_EPISODES} rollouts: the mean episode return and success % of each run's "
                f"first {FIRST_EPISODES} online rollout episodes (train.csv phase online rows, in order); both means over seeds. Ratio: per run first-{FIRST_EPISODES} return / step-0 return "
                "(runs with a step-0 return > 0), mean over seeds; below 1 the rollout policy does worse than the policy it explores from.",
                f"step-0 eval: the evaluation at 0 env steps (after offline pretraining; eval.csv return, success\\_once \\%); first {FIRST_EPISODES} rollouts: the mean episode return and success \\% of each run's "
                f"first {FIRST_EPISODES} online rollout episodes (train.csv phase online rows, in order); both means over seeds. Ratio: per run first-{FIRST_EPISODES} return / step-0 return "
                "(runs with a step-0 return $>$ 0), mean over seeds; below 1 the rollout policy does worse than the policy it explores from.",
            ),
            Note(
                "Online batch share: per run the mean over its online rows of online_batch_share (the fraction of the episode's update batches' windows drawn from online episodes), as %, mean over seeds; "
                "return targets: per run the mean of train.csv rollout_target, eval_target, g_star, mean over seeds; — where the records do not log the column (records written before it existed).",
                r"Online batch share: per run the mean over its online rows of online\_batch\_share (the fraction of the episode's update batches' windows drawn from online episodes), as \%, mean over seeds; "
                r"return targets: per run the mean of train.csv rollout\_target, eval\_target, g\_star, mean over seeds; --- where the records do not log the column (records written before it existed).",
            ),
            Note(
                f"Online gain: per run final success_once minus step-0 success_once, in points. Per-seed values of every column: {SEEDS_FILE}.",
                f"Online gain: per run final success\\_once minus step-0 success\\_once, in points. Per-seed values of every column: {SEEDS_FILE.replace('_', chr(92) + '_')}.",
            ),
        ],
        missing_note=Note(
            "— in an estimate column: no run has the value (no step-0 evaluation, no online episode, or a step-0 return of 0; for the share, a column the records do not log).",
            "--- in an estimate column: no run has the value (no step-0 evaluation, no online episode, or a step-0 return of 0; for the share, a column the records do not log).",
        ),
    )


def return_curves(evals: pd.DataFrame, online: pd.DataFrame, runs: pd.DataFrame) -> tuple[dict[tuple[str, str], figures.ReturnCurves], list[str]]:
    """(task, method) -> mean evaluation return per evaluation point and mean online rollout return
    per interval between evaluation points, over seeds; for DT-family (task, method) with online
    rows; and a note for each (task, method) left out for lack of common evaluation points."""
    curves: dict[tuple[str, str], figures.ReturnCurves] = {}
    notes = []
    for (task, method), of in runs.groupby(["task", "method"], sort=True):
        rollouts = online[online["run_id"].isin(set(of["run_id"]))]
        if rollouts.empty:
            continue
        rows = evals[evals["run_id"].isin(set(of["run_id"]))]
        wide = rows.pivot_table(index="run_id", columns="env_steps", values="return", aggfunc="first").dropna(axis=1, how="any")
        if wide.shape[1] < 2:
            notes.append(f"{method_label(method)} on {task}: the seeds share fewer than two evaluation points with a return; no rollout-vs-evaluation curve.")
            continue
        points = wide.columns.to_numpy(dtype=float)
        # interval i is (points[i], points[i + 1]]; episodes past the last point go to the last interval
        bins = np.clip(np.searchsorted(points, rollouts["env_steps"].to_numpy(dtype=float), side="left") - 1, 0, len(points) - 2)
        per_seed = rollouts.assign(bin=bins).groupby(["run_id", "bin"])["episode_return"].mean().groupby(level="bin").mean()
        middles = (points[:-1] + points[1:]) / 2
        curves[(str(task), str(method))] = figures.ReturnCurves(
            points, wide.mean(axis=0).to_numpy(dtype=float), middles[per_seed.index.to_numpy(dtype=int)], per_seed.to_numpy(dtype=float), int(wide.shape[0])
        )
    return curves, notes


def online_phase_section(report: Report, main: pd.DataFrame, evals: pd.DataFrame, online: pd.DataFrame, opts: ReportOptions) -> None:
    """The table, the per-seed CSV and the figure, over the main-table runs of the DT family
    (`evals`, `online`: their frames, method names as in the main tables)."""
    runs = main[[is_dt_family(m) for m in main["method"]]]
    if runs.empty:
        return
    seeds = per_seed(runs.sort_values(["task", "method", "seed"], kind="stable"), evals, online)
    table = online_table(report, seeds, opts)
    report.table(
        SECTION,
        table,
        f"The DT family's online phase per task: how its first {FIRST_EPISODES} stochastic rollouts compare with the evaluation they start from (the exploration gap), "
        "the share of online windows in its update batches, its return targets, and how many success points the online phase added.",
        extra={SEEDS_FILE: seeds_csv(seeds)},
    )
    curves, notes = return_curves(evals, online[online["run_id"].isin(set(runs["run_id"]))], runs)
    report.notes.extend(notes)
    if not curves:
        return
    panels = []
    for task in task_order({t for t, _ in curves}):
        of_task = {m: c for (t, m), c in curves.items() if t == task}
        panels.append((task_label(task) if task_label(task) == task else f"{task_label(task)} ({task})", of_task))
        for method, c in of_task.items():
            for x, v in zip(c.eval_steps, c.eval_return, strict=True):
                report.result("online_returns", task, method, "eval_return", value=float(v), n=c.n, x=int(x))
            for x, v in zip(c.rollout_steps, c.rollout_return, strict=True):
                report.result("online_returns", task, method, "rollout_return", value=float(v), n=c.n, x=float(x))
    methods = method_order({m for _, m in curves})
    report.figure(
        SECTION,
        "online_returns",
        "Rollout vs evaluation return",
        "Per task and DT-family method, the mean over seeds of the evaluation return at each evaluation point (solid, markers) and of the online rollout episodes' returns "
        "binned into the intervals between evaluation points (dashed, drawn at each interval's middle: a seed's mean over its episodes ending in the interval, then the mean over seeds); "
        "a dashed line under the solid one is the exploration gap.",
        figures.rollout_vs_eval("Online rollouts (dashed) vs evaluations (solid): episode return", panels, methods),
    )
