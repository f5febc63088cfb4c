"""Published learning curves beside ours: `harness report --reference-curves FILE`.

Issue 32's credibility runs ask whether an RL baseline learns where a published reference says
it should. FILE (YAML) lists reference curves, one per (task, method):

    - task: lift
      method: sac
      label: rlkit SAC, robosuite v1.0 benchmark (Panda, OSC_POSE)
      source: ARISE-Initiative/robosuite-benchmark runs/Lift-Panda-OSC-POSE-SEED*/progress.csv
      horizon: 500                    # the reference's evaluation episode length
      return:                         # env steps: [lowest, highest] evaluation return over its seeds
        5800: [5.8, 6.9]
        30800: [3.3, 65.9]
      first_success: [33300, 35800]   # per reference seed, the env steps of its first evaluation with a success

Episode lengths differ between a reference and a harness task (500 against lift's 100), so
returns are compared per step: evaluation return / horizon (the run's recorded horizon; its
evaluations run to the horizon unless the budget ends episodes on success). Per curve with
finished runs, the section draws each seed's return per step and success over env steps beside
the reference's band, and its table gives, per seed, the first evaluation with a success
(success_once > 0) against the reference's first successes, and the verdict:

- "learns as the reference does": a first success no later than the reference's latest;
- "learns later than the reference": a first success after the reference's latest;
- "no success by N env steps (the reference: every seed by M)": ran past M without one;
- "not run as far as the reference's first successes": stopped before M without one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from harness.errors import UserError
from harness.report import figures
from harness.report.layout import method_label, method_label_tex, task_label
from harness.report.model import Report
from harness.report.tables import Column, Note, Row, Table, TextCell, escape_latex

SECTION = "Published reference curves"
KEYS = {"task", "method", "label", "source", "horizon", "return", "first_success"}


@dataclass(frozen=True)
class ReferenceCurve:
    task: str
    method: str
    label: str
    source: str
    horizon: int
    steps: np.ndarray  # env steps of the return band
    low: np.ndarray  # lowest evaluation return over the reference's seeds (per episode, not per step)
    high: np.ndarray
    first_success: tuple[int, ...]  # per reference seed


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(float(value)):
        raise UserError(f"{where}: {value!r} is not a finite number")
    return float(value)


def _curve(entry: object, path: Path, index: int) -> ReferenceCurve:
    where = f"{path}, curve {index + 1}"
    if not isinstance(entry, dict):
        raise UserError(f"{where}: must be a mapping with keys {', '.join(sorted(KEYS))}")
    missing, unknown = KEYS - set(entry), set(entry) - KEYS
    if missing or unknown:
        raise UserError(f"{where}: " + "; ".join(p for p in (f"missing {', '.join(sorted(missing))}" if missing else "", f"unknown {', '.join(sorted(map(str, unknown)))}" if unknown else "") if p) + f" (valid keys: {', '.join(sorted(KEYS))})")
    horizon = _number(entry["horizon"], f"{where}, horizon")
    if horizon < 1 or horizon != int(horizon):
        raise UserError(f"{where}, horizon: {entry['horizon']!r} must be a whole number >= 1")
    band = entry["return"]
    if not isinstance(band, dict) or not band:
        raise UserError(f"{where}, return: must map env steps to [lowest, highest]")
    points = []
    for steps, pair in band.items():
        at = f"{where}, return at {steps}"
        if not isinstance(pair, list) or len(pair) != 2:
            raise UserError(f"{at}: {pair!r} must be [lowest, highest]")
        low, high = (_number(v, at) for v in pair)
        if low > high:
            raise UserError(f"{at}: lowest {low:g} is above highest {high:g}")
        points.append((_number(steps, f"{where}, return key"), low, high))
    points.sort()
    firsts = entry["first_success"]
    if not isinstance(firsts, list) or not firsts:
        raise UserError(f"{where}, first_success: must list each reference seed's env steps of its first success")
    return ReferenceCurve(
        str(entry["task"]),
        str(entry["method"]),
        str(entry["label"]),
        str(entry["source"]),
        int(horizon),
        np.array([p[0] for p in points]),
        np.array([p[1] for p in points]),
        np.array([p[2] for p in points]),
        tuple(sorted(int(_number(v, f"{where}, first_success")) for v in firsts)),
    )


def load_reference_curves(path: Path) -> list[ReferenceCurve]:
    """The curves of a reference-curves file; UserError (one line) when it is missing or malformed."""
    if not path.is_file():
        raise UserError(f"--reference-curves {path}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise UserError(f"--reference-curves {path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, list) or not data:
        raise UserError(f"--reference-curves {path}: must be a list of curves (task, method, label, source, horizon, return, first_success)")
    curves = [_curve(entry, path, i) for i, entry in enumerate(data)]
    seen = [(c.task, c.method) for c in curves]
    if len(set(seen)) != len(seen):
        raise UserError(f"--reference-curves {path}: one curve per (task, method); {sorted({s for s in seen if seen.count(s) > 1})} repeat")
    return curves


def first_success(evals: pd.DataFrame) -> int | None:
    """The env steps of a run's first evaluation with success_once > 0 (None: none)."""
    hits = evals[evals["success_once"] > 0]
    return int(hits["env_steps"].min()) if len(hits) else None


def verdict(first: int | None, last_steps: int, reference: tuple[int, ...]) -> str:
    latest = max(reference)
    if first is not None:
        return "learns as the reference does" if first <= latest else "learns later than the reference"
    if last_steps >= latest:
        return f"no success by {last_steps:,} env steps (the reference: every seed by {latest:,})"
    return "not run as far as the reference's first successes"


def _runs_of(curve: ReferenceCurve, runs: pd.DataFrame, evals: pd.DataFrame) -> list[tuple[int, pd.DataFrame, float]]:
    """(seed, its evaluations sorted by env steps, its horizon) per finished run of the curve's (task, method)."""
    chosen = runs[(runs["task"] == curve.task) & (runs["method"] == curve.method)].sort_values("seed")
    out = []
    for run_id, seed, horizon in zip(chosen["run_id"], chosen["seed"], chosen["horizon"], strict=True):
        of_run = evals[evals["run_id"] == run_id].sort_values("env_steps")
        if len(of_run) and not math.isnan(horizon):
            out.append((int(seed), of_run, float(horizon)))
    return out


def _band_text(curve: ReferenceCurve, steps: int) -> str:
    """The reference's return-per-step band at its last point at or before `steps` ("—" before its first)."""
    at = np.flatnonzero(curve.steps <= steps)
    if not len(at):
        return "—"
    i = int(at[-1])
    return f"{curve.low[i] / curve.horizon:.3f}–{curve.high[i] / curve.horizon:.3f} @ {int(curve.steps[i]):,}"


def _table(curve: ReferenceCurve, seeds: list[tuple[int, pd.DataFrame, float]], report: Report) -> Table:
    columns = [
        Column("first", "first success (env steps)", "first success (env steps)", None),
        Column("last", "last evaluation: env steps, return/step, success", "last evaluation: env steps, return/step, success", None),
        Column("reference", "reference return/step (its seeds' range)", "reference return/step (its seeds' range)", None),
        Column("verdict", "verdict", "verdict", None),
    ]
    rows, cells = [], {}
    for seed, evals, horizon in seeds:
        key = f"seed{seed}"
        rows.append(Row(key, f"seed {seed}", f"seed {seed}"))
        first = first_success(evals)
        last = evals.iloc[-1]
        steps, per_step, success = int(last["env_steps"]), float(last["return"]) / horizon, float(last["success_once"])
        texts = {
            "first": f"{first:,}" if first is not None else "none",
            "last": f"{steps:,}: {per_step:.3f}, {success * 100:.0f}%",
            "reference": _band_text(curve, steps),
            "verdict": verdict(first, steps, curve.first_success),
        }
        for column, text in texts.items():
            cells[(key, column)] = TextCell(text, escape_latex(text).replace("—", "---").replace("–", "--"))
        report.result("reference_curve", curve.task, curve.method, "first_success_env_steps", value=float(first) if first is not None else math.nan, n=1, x=seed)
        report.result("reference_curve", curve.task, curve.method, "last_return_per_step", value=per_step, n=1, x=seed)
    firsts = ", ".join(f"{s:,}" for s in curve.first_success)
    note = f"Reference: {curve.label}; {len(curve.first_success)} seeds, first successes at {firsts} env steps; evaluation episodes of {curve.horizon} steps. Source: {curve.source}. Return/step: evaluation return / horizon (ours: the run's horizon). First success: the first evaluation with success_once > 0."
    return Table(
        f"reference_{curve.task}_{curve.method}".replace("-", "_"),
        f"{method_label(curve.method)} on {task_label(curve.task)} against {curve.label}",
        "Seed",
        columns,
        rows,
        cells,
        ci_note=False,
        caption_tex=f"{method_label_tex(curve.method)} on {escape_latex(task_label(curve.task))}: first success and return per step against a published reference.",
        notes=[Note(note, escape_latex(note))],
    )


def reference_curves_section(report: Report, runs: pd.DataFrame, evals: pd.DataFrame, curves: list[ReferenceCurve]) -> None:
    """A table and a figure per curve (load_reference_curves) whose (task, method) has finished runs."""
    for curve in curves:
        seeds = _runs_of(curve, runs, evals)
        if not seeds:
            continue
        table = _table(curve, seeds, report)
        report.table(SECTION, table, f"Does {method_label(curve.method)} learn on {task_label(curve.task)} where {curve.label} did? First success and return per step, per seed.")
        ours = [(seed, e["env_steps"].to_numpy(dtype=float), e["return"].to_numpy(dtype=float) / horizon, e["success_once"].to_numpy(dtype=float) * 100) for seed, e, horizon in seeds]
        band = (curve.steps, curve.low / curve.horizon, curve.high / curve.horizon)
        rendered = figures.reference_curve(f"{method_label(curve.method)} on {task_label(curve.task)}", curve.label, curve.method, ours, band, curve.first_success)
        report.figure(SECTION, table.key, table.title, "Evaluation return per step (left) and success (right) over online env steps, each seed a line, beside the reference's range over its seeds (band) and its first successes (ticks).", rendered)
