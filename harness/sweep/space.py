"""Search spaces: one YAML file per study in `sweeps/`, resolved against a method's config.

    description: what the study is for
    method: e2dt              # the method whose config keys the params are (checked)
    task: nut_assembly        # defaults for --task / --budget / --mode / --trials / --seeds-per-trial
    budget: quick
    mode: tpe                 # tpe (Optuna search) or grid (one-at-a-time)
    trials: 40
    seeds_per_trial: 3
    fixed: {key: value}       # overrides applied to every trial (beside the swept params)
    params:
      eta:      {low: 0.3, high: 0.95, grid: [0.3, 0.6, 0.7, 0.8, 0.95]}
      lr:       {low: 1.0e-4, high: 1.0e-2, log: true}
      H:        {choices: [10, 20, 30, 50]}
      K:        {scale_by: default, low: 0.5, high: 1.5, grid: [0.5, 1.0, 1.5]}
    pruner: {type: median, n_startup_trials: 5, n_warmup_seeds: 1}   # or {type: none}
    sampler: {n_startup_trials: 10, seed: 0}                         # TPE
    claims:                   # the paper's statements, checked in claims.json
      eta: {stable: [0.6, 0.8], tolerance: 0.1}

A param is a range (`low`, `high`, optional `log`, `step`) or a list of `choices`; its type
(int or float) is the type of the method's default for that key. `grid` lists the values the
one-at-a-time mode tries (choices and small int ranges need none).

Budget-relative params: `scale_by: default` makes the numbers multipliers of the method's own
value for the run's task and budget (its `budgets:` section), `scale_by: online_steps`
(or offline_steps, eval_every) fractions of that field of the budget; ints stay ints (rounded,
at least 1). E²DT's refresh period K is swept as 0.5x-1.5x its per-budget default: at the
paper budget (default 10000 updates) that is the paper's K in [5k, 15k].
Every value is checked with the method's own override parser (harness.method_config).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from harness.errors import UserError
from harness.method_config import default_config, parse_overrides, resolve_config
from harness.protocol.budget import Budget, get_budget

TOP_KEYS = {"description", "method", "task", "budget", "mode", "trials", "seeds_per_trial", "fixed", "params", "pruner", "sampler", "claims"}
PARAM_KEYS = {"low", "high", "log", "step", "choices", "grid", "scale_by", "help"}
SCALE_FIELDS = ("default", "online_steps", "offline_steps", "eval_every")
MODES = ("tpe", "grid")
PRUNERS = ("median", "none")
MAX_ENUMERATED_INT_GRID = 12


@dataclass(frozen=True)
class Param:
    """One swept hyperparameter, resolved for one budget."""

    name: str
    kind: str  # float, int, categorical
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    step: float | int | None = None
    choices: tuple[Any, ...] | None = None
    grid: tuple[Any, ...] | None = None
    scale_by: str | None = None

    def distribution(self) -> Any:
        import optuna.distributions as d

        if self.kind == "categorical":
            return d.CategoricalDistribution(list(self.choices or ()))
        if self.kind == "int":
            return d.IntDistribution(int(self.low), int(self.high), log=self.log, step=int(self.step or 1))
        return d.FloatDistribution(float(self.low), float(self.high), log=self.log, step=self.step)

    def contains(self, value: Any) -> bool:
        if self.kind == "categorical":
            return value in (self.choices or ())
        return value is not None and self.low <= value <= self.high

    def describe(self) -> str:
        if self.kind == "categorical":
            text = f"one of {list(self.choices or ())}"
        else:
            text = f"{self.kind} in [{self.low}, {self.high}]" + (" (log)" if self.log else "") + (f" step {self.step}" if self.step else "")
        if self.scale_by == "default":
            text += " (multiples of the method's default for this budget)"
        elif self.scale_by:
            text += f" (scaled by the budget's {self.scale_by})"
        return text


@dataclass(frozen=True)
class SearchSpace:
    """A space file resolved for (method, task, budget): what every trial of a study sweeps."""

    name: str
    path: str
    method: str
    task: str
    budget: str
    params: dict[str, Param]
    defaults: dict[str, Any]  # the method's value of each swept key for this task and budget
    fixed: tuple[tuple[str, Any], ...] = ()
    pruner: dict[str, Any] = field(default_factory=dict)
    sampler: dict[str, Any] = field(default_factory=dict)
    claims: dict[str, dict[str, Any]] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)

    def fingerprint(self) -> str:
        """Changes when what a trial means changes (so a resumed study can refuse a different space)."""
        blob = json.dumps(
            {"params": {n: p.describe() for n, p in self.params.items()}, "fixed": [list(kv) for kv in self.fixed], "method": self.method, "task": self.task, "budget": self.budget},
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:12]


def read_space_file(path: Path | str) -> dict[str, Any]:
    """The raw YAML, structurally checked (no method needed)."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise UserError(f"--space {path}: no such file") from None
    except yaml.YAMLError as exc:
        raise UserError(f"--space {path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, dict):
        raise UserError(f"--space {path}: expected a mapping with a `params` section")
    unknown = sorted(set(raw) - TOP_KEYS)
    if unknown:
        raise UserError(f"--space {path}: unknown key(s) {unknown} (valid: {', '.join(sorted(TOP_KEYS))})")
    params = raw.get("params")
    if not isinstance(params, dict) or not params:
        raise UserError(f"--space {path}: `params` must map at least one hyperparameter to its range or choices")
    for name, spec in params.items():
        if not isinstance(spec, dict):
            raise UserError(f"--space {path}: params.{name} must be a mapping (low/high, choices, grid, ...)")
        bad = sorted(set(spec) - PARAM_KEYS)
        if bad:
            raise UserError(f"--space {path}: params.{name}: unknown key(s) {bad} (valid: {', '.join(sorted(PARAM_KEYS))})")
        has_range = "low" in spec or "high" in spec
        if has_range == ("choices" in spec):
            raise UserError(f"--space {path}: params.{name} needs either low/high or choices (not both)")
        if has_range and not ("low" in spec and "high" in spec):
            raise UserError(f"--space {path}: params.{name} needs both low and high")
        if "choices" in spec and (not isinstance(spec["choices"], list) or not spec["choices"]):
            raise UserError(f"--space {path}: params.{name}.choices must be a non-empty list")
        if "grid" in spec and (not isinstance(spec["grid"], list) or not spec["grid"]):
            raise UserError(f"--space {path}: params.{name}.grid must be a non-empty list")
        if spec.get("scale_by") is not None and spec["scale_by"] not in SCALE_FIELDS:
            raise UserError(f"--space {path}: params.{name}.scale_by {spec['scale_by']!r} (valid: {', '.join(SCALE_FIELDS)})")
        if has_range and not spec["low"] < spec["high"]:
            raise UserError(f"--space {path}: params.{name}: low {spec['low']} must be below high {spec['high']}")
    if raw.get("mode") is not None and raw["mode"] not in MODES:
        raise UserError(f"--space {path}: mode {raw['mode']!r} (valid: {', '.join(MODES)})")
    pruner = raw.get("pruner") or {}
    if pruner.get("type", "median") not in PRUNERS:
        raise UserError(f"--space {path}: pruner.type {pruner.get('type')!r} (valid: {', '.join(PRUNERS)})")
    for name, claim in (raw.get("claims") or {}).items():
        if name not in params:
            raise UserError(f"--space {path}: claims.{name}: not a swept param (params: {', '.join(params)})")
        stable = (claim or {}).get("stable")
        if not (isinstance(stable, list) and len(stable) == 2 and stable[0] <= stable[1]):
            raise UserError(f"--space {path}: claims.{name}.stable must be [low, high]")
    return raw


def _check_value(method: str, name: str, value: Any, where: str) -> Any:
    try:
        return dict(parse_overrides(method, [f"{name}={json.dumps(value)}"]))[name]
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None


def _scaled(value: Any, base: int) -> int:
    return max(1, int(round(float(value) * base)))


def resolve_param(method: str, name: str, spec: dict[str, Any], default: Any, budget: Budget, where: str) -> Param:
    scale_by = spec.get("scale_by")
    base: float | int | None = None
    if scale_by == "default":
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise UserError(f"{where}: params.{name}: scale_by: default needs a numeric default, {method} has {default!r}")
        base = default
    elif scale_by:
        base = int(getattr(budget, scale_by))

    def scale(value: Any) -> Any:
        if base is None:
            return value
        if isinstance(base, float):
            return float(value) * base
        return _scaled(value, base)

    grid = [scale(v) for v in spec["grid"]] if "grid" in spec else None
    if "choices" in spec:
        choices = list(dict.fromkeys(scale(v) for v in spec["choices"]))
        choices = [_check_value(method, name, v, where) for v in choices]
        param = Param(name, "categorical", choices=tuple(choices), scale_by=scale_by)
        grid = list(choices) if grid is None else grid
    else:
        low, high = scale(spec["low"]), scale(spec["high"])
        integer = (base is not None and not isinstance(base, float)) or (isinstance(default, int) and not isinstance(default, bool))
        if isinstance(default, (bool, str, list, dict)):
            raise UserError(f"{where}: {method} key {name!r} is a {type(default).__name__} (default {default!r}): sweep it with `choices`")
        step = spec.get("step")
        if integer:
            if any(float(v) != int(float(v)) for v in (low, high)):
                raise UserError(f"{where}: {name} is an int key: low/high must be whole numbers (got {low}, {high})")
            low, high = int(low), int(high)
            if low >= high:
                raise UserError(f"{where}: {name} spans [{low}, {high}] under budget {budget.name!r}: widen it")
            param = Param(name, "int", low, high, bool(spec.get("log", False)), int(step) if step else None, scale_by=scale_by)
            if grid is None and (high - low) // int(step or 1) + 1 <= MAX_ENUMERATED_INT_GRID:
                grid = list(range(low, high + 1, int(step or 1)))
        else:
            param = Param(name, "float", float(low), float(high), bool(spec.get("log", False)), float(step) if step else None, scale_by=scale_by)
        for bound in (param.low, param.high):
            _check_value(method, name, bound, where)
    if grid is not None:
        checked = []
        for value in grid:
            value = _check_value(method, name, value, where)
            if not param.contains(value):
                raise UserError(f"{where}: params.{name}.grid value {value!r} is outside the param's range ({param.describe()})")
            checked.append(value)
        param = Param(**{**param.__dict__, "grid": tuple(dict.fromkeys(checked))})
    return param


def load_space(path: Path | str, method: str, task: str, budget_name: str, overrides: list[str] | None = None) -> SearchSpace:
    """Read and resolve a space file for (method, task, budget); `overrides` are extra --set pairs."""
    raw = read_space_file(path)
    where = f"--space {path}"
    if raw.get("method") and raw["method"] != method:
        raise UserError(f"{where} is a space for method {raw['method']!r}, not {method!r} (give --method {raw['method']} or another --space)")
    budget = get_budget(budget_name)
    defaults_all = resolve_config(method, task, budget_name, ())
    known = default_config(method)
    params = {}
    for name, spec in raw["params"].items():
        if name not in known:
            raise UserError(f"{where}: params.{name}: unknown key for method {method!r} (valid: {', '.join(sorted(known))})")
        params[name] = resolve_param(method, name, spec, defaults_all.get(name), budget, where)
    fixed_pairs = [f"{k}={json.dumps(v)}" for k, v in (raw.get("fixed") or {}).items()] + list(overrides or [])
    fixed = dict(parse_overrides(method, fixed_pairs))
    clash = sorted(set(fixed) & set(params))
    if clash:
        raise UserError(f"{where}: {', '.join(clash)} is both swept and fixed (--set / fixed:): drop one")
    defaults = {name: defaults_all.get(name) for name in params}
    return SearchSpace(
        name=Path(path).stem,
        path=str(path),
        method=method,
        task=task,
        budget=budget_name,
        params=params,
        defaults=defaults,
        fixed=tuple(sorted(fixed.items())),
        pruner=dict(raw.get("pruner") or {}),
        sampler=dict(raw.get("sampler") or {}),
        claims={k: dict(v) for k, v in (raw.get("claims") or {}).items()},
        raw=raw,
    )
