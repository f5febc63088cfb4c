"""What a sweep leaves for `harness report`'s Sensitivity section, in <results>/sweeps/<study>/:

    study.json        what the study is (method, task, budget, mode, seeds, cap, command,
                      storage), its trial counts by state and its best trial
    trials.csv        study.trials_dataframe(): one row per trial (params, value, state,
                      user_attrs: run_ids, overrides, per-seed final_success_once, varied, ...)
    runs.csv          one row per (trial, seed): trial, state, varied, seed, run_id, final success
    importances.json  optuna.importance.get_param_importances (fANOVA, seed 0), when at least
                      two complete trials vary some param (else a note saying why not)
    sensitivity.csv   success vs each param: mean final success and a 95% bootstrap CI over
                      the runs (seeds) of the complete trials at each value (grid mode: the
                      trials varying that param plus the baseline; TPE: values, or quantile
                      bins for continuous params)
    claims.json       each `claims:` entry of the space (e.g. "stable for eta in [0.6, 0.8]"):
                      the means inside the interval, their spread, and whether the spread is
                      within the claim's tolerance (default 0.1 success)
    slice_<param>.png trial values vs the param (pruned trials grey) with the means and CIs,
                      the claimed stable interval shaded

All of it is a pure function of the study and the run records (bootstrap seeded), so it can be
regenerated any time: `harness sweep ... --report-only`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import optuna
from optuna.trial import TrialState

from harness.protocol.budget import get_budget
from harness.records.atomic_files import write_json_atomic

BOOTSTRAP = 2000
MAX_EXACT_VALUES = 6
BINS = 5


def bootstrap_ci(values: list[float], level: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    data = np.asarray(values, dtype=float)
    mean = float(data.mean())
    if len(data) < 2:
        return mean, mean, mean
    rng = np.random.default_rng(seed)
    means = data[rng.integers(0, len(data), size=(BOOTSTRAP, len(data)))].mean(axis=1)
    lo, hi = np.quantile(means, [(1 - level) / 2, 1 - (1 - level) / 2])
    return mean, float(lo), float(hi)


def _numeric(values: list[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _trial_runs(trial: optuna.trial.FrozenTrial) -> list[tuple[str, float]]:
    run_ids = trial.user_attrs.get("run_ids") or []
    finals = trial.user_attrs.get("final_success_once") or []
    return list(zip(run_ids, finals, strict=False))


def sensitivity_rows(trials: list[optuna.trial.FrozenTrial], params: list[str], mode: str, defaults: dict[str, Any]) -> list[dict[str, Any]]:
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    rows: list[dict[str, Any]] = []
    for name in params:
        chosen = [t for t in complete if name in t.params and (mode != "grid" or t.user_attrs.get("varied") in (name, "baseline"))]
        values = [t.params[name] for t in chosen]
        groups: list[tuple[Any, float | None, float | None, list[optuna.trial.FrozenTrial]]] = []
        distinct = list(dict.fromkeys(values))
        if not chosen:
            continue
        if _numeric(distinct) and len(distinct) > MAX_EXACT_VALUES:
            edges = np.unique(np.quantile(np.asarray(values, float), np.linspace(0, 1, BINS + 1)))
            for i in range(len(edges) - 1):
                lo, hi = float(edges[i]), float(edges[i + 1])
                members = [t for t in chosen if lo <= t.params[name] <= hi if (i == len(edges) - 2 or t.params[name] < hi)]
                if members:
                    groups.append((float(np.mean([t.params[name] for t in members])), lo, hi, members))
        else:
            order = sorted(distinct, key=lambda v: (v is None, v if _numeric([v]) else str(v)))
            for value in order:
                groups.append((value, None, None, [t for t in chosen if t.params[name] == value]))
        for value, lo, hi, members in groups:
            runs = dict(r for t in members for r in _trial_runs(t))
            if not runs:
                continue
            mean, ci_lo, ci_hi = bootstrap_ci(list(runs.values()))
            rows.append(
                {
                    "param": name,
                    "value": value,
                    "bin_low": lo,
                    "bin_high": hi,
                    "is_default": lo is None and value == defaults.get(name),
                    "n_trials": len(members),
                    "n_runs": len(runs),
                    "mean_final_success": round(mean, 6),
                    "ci_low": round(ci_lo, 6),
                    "ci_high": round(ci_hi, 6),
                }
            )
    return rows


def claim_checks(rows: list[dict[str, Any]], claims: dict[str, dict[str, Any]], scales: dict[str, int | None]) -> dict[str, Any]:
    out = {}
    for name, claim in claims.items():
        lo, hi = claim["stable"]
        scale = scales.get(name)
        if scale and isinstance(scale, float):
            lo, hi = lo * scale, hi * scale
        elif scale:
            lo, hi = max(1, round(lo * scale)), max(1, round(hi * scale))
        tolerance = float(claim.get("tolerance", 0.1))
        mine = [r for r in rows if r["param"] == name and _numeric([r["value"]])]
        inside = [r for r in mine if lo <= r["value"] <= hi]
        outside = [r for r in mine if not lo <= r["value"] <= hi]
        means_in = [r["mean_final_success"] for r in inside]
        spread = (max(means_in) - min(means_in)) if len(means_in) >= 2 else None
        out[name] = {
            "claim": f"stable for {name} in [{lo}, {hi}]",
            "interval": [lo, hi],
            "tolerance": tolerance,
            "values_inside": [r["value"] for r in inside],
            "means_inside": means_in,
            "ci_inside": [[r["ci_low"], r["ci_high"]] for r in inside],
            "spread_inside": spread,
            "best_inside": max(means_in) if means_in else None,
            "best_outside": max((r["mean_final_success"] for r in outside), default=None),
            "holds": None if spread is None else bool(spread <= tolerance),
            "note": "" if spread is not None else "fewer than two evaluated values inside the interval",
        }
    return out


def _cell(value: Any) -> Any:
    if isinstance(value, (list, dict, tuple)):
        return json.dumps(value, default=str)
    return value


def write_trials_csv(study: optuna.Study, path: Path) -> None:
    frame = study.trials_dataframe(attrs=("number", "value", "state", "params", "user_attrs", "datetime_start", "datetime_complete", "duration"))
    for column in frame.columns:
        if frame[column].dtype == object:
            frame[column] = frame[column].map(_cell)
    tmp = path.with_name(path.name + ".tmp")
    frame.to_csv(tmp, index=False)
    tmp.replace(path)


def write_runs_csv(trials: list[optuna.trial.FrozenTrial], params: list[str], path: Path) -> None:
    import pandas as pd

    rows = []
    for t in trials:
        run_ids = t.user_attrs.get("run_ids") or []
        seeds = t.user_attrs.get("seeds") or []
        finals = t.user_attrs.get("final_success_once") or []
        for i, run_id in enumerate(run_ids):
            rows.append(
                {
                    "trial": t.number,
                    "state": t.state.name,
                    "varied": t.user_attrs.get("varied", ""),
                    "seed": seeds[i] if i < len(seeds) else None,
                    "run_id": run_id,
                    "final_success_once": finals[i] if i < len(finals) else None,
                    **{f"params_{p}": t.params.get(p) for p in params},
                }
            )
    frame = pd.DataFrame(rows, columns=["trial", "state", "varied", "seed", "run_id", "final_success_once", *[f"params_{p}" for p in params]])
    tmp = path.with_name(path.name + ".tmp")
    frame.to_csv(tmp, index=False)
    tmp.replace(path)


def importances(study: optuna.Study, params: list[str]) -> dict[str, Any]:
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    varying = [p for p in params if len({repr(t.params.get(p)) for t in complete if p in t.params}) > 1]
    if len(complete) < 2 or not varying:
        return {"importances": {}, "note": f"needs >= 2 complete trials that vary some param ({len(complete)} complete, varying: {varying or 'none'})"}
    if len({t.value for t in complete}) < 2:
        return {"importances": dict.fromkeys(varying, 0.0), "note": "every complete trial has the same value: no param explains any variance"}
    try:
        evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
        values = optuna.importance.get_param_importances(study, evaluator=evaluator, params=varying)
    except Exception as exc:  # noqa: BLE001 - e.g. too few trials for the evaluator
        return {"importances": {}, "note": f"{type(exc).__name__}: {exc}"}
    return {"importances": {k: float(v) for k, v in values.items()}, "evaluator": "fanova (seed 0)", "complete_trials": len(complete)}


def slice_plot(name: str, trials: list[optuna.trial.FrozenTrial], rows: list[dict[str, Any]], claim: dict[str, Any] | None, log: bool, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = [
        (t.params[name], t.value if t.value is not None else (t.user_attrs.get("final_success_once") or [math.nan])[-1], t.state)
        for t in trials
        if name in t.params and t.state in (TrialState.COMPLETE, TrialState.PRUNED)
    ]
    mine = [r for r in rows if r["param"] == name]
    xs_all = [p[0] for p in points] + [r["value"] for r in mine]
    numeric = _numeric(xs_all)
    labels = list(dict.fromkeys(str(x) for x in xs_all))

    def pos(x: Any) -> float:
        return float(x) if numeric else float(labels.index(str(x)))

    fig, ax = plt.subplots(figsize=(4.5, 3.2), dpi=120)
    if claim is not None and numeric:
        ax.axvspan(claim["interval"][0], claim["interval"][1], color="tab:green", alpha=0.12, label="claimed stable")
    done = [(pos(x), y) for x, y, s in points if s == TrialState.COMPLETE]
    pruned = [(pos(x), y) for x, y, s in points if s == TrialState.PRUNED]
    if done:
        ax.scatter(*zip(*done, strict=True), s=14, color="tab:blue", alpha=0.6, label="trial")
    if pruned:
        ax.scatter(*zip(*pruned, strict=True), s=14, color="grey", marker="x", alpha=0.6, label="pruned")
    if mine:
        x = [pos(r["value"]) for r in mine]
        y = [r["mean_final_success"] for r in mine]
        err = [[m - r["ci_low"] for m, r in zip(y, mine, strict=True)], [r["ci_high"] - m for m, r in zip(y, mine, strict=True)]]
        ax.errorbar(x, y, yerr=err, fmt="o-", color="tab:orange", capsize=3, label="mean, 95% CI")
    if numeric and log and all(v > 0 for v in (pos(x) for x in xs_all)):
        ax.set_xscale("log")
    if not numeric:
        ax.set_xticks(range(len(labels)), labels)
    ax.set_xlabel(name)
    ax.set_ylabel("final success (once)")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)


def export_study(study: optuna.Study, space: Any, mode: str, out_dir: Path | str, extra: dict[str, Any] | None = None) -> dict[str, Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    trials = study.get_trials(deepcopy=False)
    params = list(space.params)
    paths = {name: out / name for name in ("study.json", "trials.csv", "runs.csv", "importances.json", "sensitivity.csv", "claims.json")}
    counts = {state.name: 0 for state in TrialState}
    for t in trials:
        counts[t.state.name] += 1
    best = None
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    if complete:
        top = max(complete, key=lambda t: (t.value, -t.number))
        best = {"number": top.number, "value": top.value, "params": top.params, "run_ids": top.user_attrs.get("run_ids")}
    write_json_atomic(
        paths["study.json"],
        {
            "study": study.study_name,
            **(extra or {}),
            "description": study.user_attrs.get("harness_sweep"),
            "command": study.user_attrs.get("command"),
            "counts": counts,
            "best": best,
            "params": {n: p.describe() for n, p in space.params.items()},
            "defaults": space.defaults,
        },
    )
    if trials:
        write_trials_csv(study, paths["trials.csv"])
    write_runs_csv(trials, params, paths["runs.csv"])
    write_json_atomic(paths["importances.json"], importances(study, params))
    rows = sensitivity_rows(trials, params, mode, space.defaults)
    import pandas as pd

    frame = pd.DataFrame(rows, columns=["param", "value", "bin_low", "bin_high", "is_default", "n_trials", "n_runs", "mean_final_success", "ci_low", "ci_high"])
    frame.to_csv(paths["sensitivity.csv"], index=False)
    budget = get_budget(space.budget)
    scales = {n: (space.defaults[n] if p.scale_by == "default" else int(getattr(budget, p.scale_by)) if p.scale_by else None) for n, p in space.params.items()}
    claims = claim_checks(rows, space.claims, scales)
    write_json_atomic(paths["claims.json"], claims)
    for name, param in space.params.items():
        path = out / f"slice_{name}.png"
        slice_plot(name, trials, rows, claims.get(name), param.log, path)
        paths[path.name] = path
    return paths
