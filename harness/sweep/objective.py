"""A trial's objective: mean final success (summary.json `final_success_once`) over its seeds.

A trial's runs are ordinary run folders: RunSpec(method, task, seed, budget, overrides) with
the trial's params plus the space's `fixed` values and `--set` pairs, all checked by the
method's override parser. A TPE trial overrides every swept key; a one-at-a-time grid trial
overrides only the key it varies (its baseline overrides none, so its runs are the method's
`default` variant, the same folders `harness run` makes); the run ids are kept on the trial
(`user_attrs["run_ids"]`) so reports find them. The seeds of a trial run one after another in
the sweep worker (trials run in parallel across workers).

Intermediate values for pruning: after seed s (0-based) finishes, its eval.csv is read and,
for each evaluation j of the E the budget schedules, the mean `success_once` over seeds 0..s
at that evaluation is reported at step s*E + j. Every trial reports the same steps for the
same (seeds so far, eval point), so Optuna's MedianPruner compares like with like; it is
asked after each seed, so a trial is pruned at a seed boundary (`n_warmup_seeds` seeds first).
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import optuna

from harness.errors import UserError
from harness.method_config import parse_overrides
from harness.protocol.budget import get_budget
from harness.protocol.spec import RunSpec
from harness.records.store import RunStore


@dataclass
class TrialSettings:
    method: str
    task: str
    budget: str
    seeds: list[int]
    distributions: dict[str, Any]  # name -> optuna distribution
    fixed: dict[str, Any]
    results: str
    data_dir: str | None = None
    device: str = "auto"
    command: str = ""
    prune: bool = True
    mode: str = "tpe"


def read_success_curve(eval_csv: Path) -> list[float]:
    """`success_once` per evaluation row, in order (complete lines only: the file may be growing)."""
    if not eval_csv.exists():
        return []
    with eval_csv.open(newline="") as handle:
        text = handle.read()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.DictReader(text.splitlines()))
    return [float(r["success_once"]) for r in rows if r.get("success_once") not in (None, "")]


def suggest(trial: optuna.Trial, distributions: dict[str, Any]) -> dict[str, Any]:
    import optuna.distributions as d

    params = {}
    for name, dist in distributions.items():
        if isinstance(dist, d.CategoricalDistribution):
            params[name] = trial.suggest_categorical(name, list(dist.choices))
        elif isinstance(dist, d.IntDistribution):
            params[name] = trial.suggest_int(name, dist.low, dist.high, step=dist.step, log=dist.log)
        else:
            params[name] = trial.suggest_float(name, dist.low, dist.high, step=dist.step, log=dist.log)
    return params


def trial_overrides(method: str, params: dict[str, Any], fixed: dict[str, Any]) -> tuple[tuple[str, Any], ...]:
    merged = {**fixed, **params}
    return parse_overrides(method, [f"{k}={json.dumps(v)}" for k, v in merged.items()])


def run_seed(spec: RunSpec, settings: TrialSettings) -> dict[str, Any]:
    """Run (or reuse) one seed's run folder; wait if another trial runs the same one right now."""
    from harness.runner import run_one

    while True:
        try:
            outcome = run_one(
                spec,
                Path(settings.results),
                Path(settings.data_dir) if settings.data_dir else None,
                settings.device,
                settings.command,
                show_progress=False,
            )
            return outcome.summary or {}
        except UserError as exc:
            if "being run by another process" not in str(exc):
                raise
            time.sleep(2.0)  # a concurrent trial with the same params runs this seed: reuse its result


class DuplicateTrial(Exception):
    """The sampler gave exactly the params of a finished trial (the worker skips it)."""

    def __init__(self, number: int) -> None:
        super().__init__(f"same parameters as finished trial {number}")
        self.number = number


def finished_twin(trial: optuna.Trial, params: dict[str, Any]) -> int | None:
    """The number of a COMPLETE or PRUNED trial with exactly these params, if there is one."""
    from optuna.trial import TrialState

    for other in trial.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)):
        if other.number != trial.number and other.params == params:
            return other.number
    return None


class TrialObjective:
    def __init__(self, settings: TrialSettings) -> None:
        self.settings = settings
        self.evals = len(get_budget(settings.budget).eval_points())

    def __call__(self, trial: optuna.Trial) -> float:
        s = self.settings
        params = suggest(trial, s.distributions)
        if s.mode != "grid" and (twin := finished_twin(trial, params)) is not None:
            raise DuplicateTrial(twin)  # grid slots are distinct by construction (prepare_study)
        if s.mode == "grid":
            # one-at-a-time: only the varied key is overridden (the baseline overrides nothing),
            # so the baseline's runs are the method's default-variant runs, shared with `harness run`
            varied = trial.user_attrs.get("varied", "baseline")
            params = {varied: params[varied]} if varied in params else {}
        overrides = trial_overrides(s.method, params, s.fixed)
        specs = [RunSpec(s.method, s.task, seed, s.budget, overrides) for seed in s.seeds]
        trial.set_user_attr("run_ids", [spec.run_id for spec in specs])
        trial.set_user_attr("overrides", {k: v for k, v in overrides})
        trial.set_user_attr("seeds", list(s.seeds))
        trial.set_user_attr("results", s.results)
        store = RunStore(s.results)
        curves: list[list[float]] = []
        finals: list[float] = []
        for index, spec in enumerate(specs):
            summary = run_seed(spec, s)
            finals.append(float(summary["final_success_once"]))
            curves.append(read_success_curve(store.folder(spec).csv("eval")))
            trial.set_user_attr("final_success_once", finals)
            for j in range(self.evals):
                values = [c[j] for c in curves if j < len(c)]
                if values:
                    trial.report(sum(values) / len(values), index * self.evals + j)
            if s.prune and index + 1 < len(specs) and trial.should_prune():
                raise optuna.TrialPruned(f"pruned after {index + 1} of {len(specs)} seeds (mean final success {sum(finals) / len(finals):.3f})")
        return sum(finals) / len(finals)
