"""Method hyperparameters: defaults <- task <- budget <- --set, from methods/configs/<name>.yaml.

A config file has the sections `defaults`, `tasks` (per-task overrides) and `budgets`
(per-budget overrides, e.g. model sizes for `smoke`), and may name a `base` config whose
sections it extends (the E²DT variants extend `dt`).
"""

from __future__ import annotations

import math
import re
from importlib import resources
from typing import Any

import yaml

from harness.errors import UserError, did_you_mean


def _read(name: str) -> dict[str, Any]:
    path = resources.files("methods").joinpath("configs", f"{name}.yaml")
    if not path.is_file():
        raise UserError(f"method {name!r} has no config file methods/configs/{name}.yaml")
    raw = yaml.safe_load(path.read_text()) or {}
    unknown = set(raw) - {"base", "defaults", "tasks", "budgets", "renamed"}
    if unknown:
        raise UserError(f"methods/configs/{name}.yaml: unknown section(s) {sorted(unknown)} (valid: base, defaults, tasks, budgets, renamed)")
    return raw


def _layers(name: str, seen: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    if name in seen:
        raise UserError(f"methods/configs: circular base chain {' -> '.join(seen + (name,))}")
    raw = _read(name)
    parent = _layers(raw["base"], seen + (name,)) if raw.get("base") else []
    return parent + [raw]


def default_config(method: str) -> dict[str, Any]:
    """The method's own defaults (after its base chain)."""
    config: dict[str, Any] = {}
    for layer in _layers(method):
        config.update(layer.get("defaults") or {})
    return config


def renamed_keys(method: str) -> dict[str, str]:
    """Old setting names -> what replaced them (a config's `renamed` section, over the base chain)."""
    renamed: dict[str, str] = {}
    for layer in _layers(method):
        renamed.update(layer.get("renamed") or {})
    return renamed


def _coerce(key: str, value: Any, default: Any) -> Any:
    """Check an override against the type of its default; int is accepted where float is."""
    if default is None or value is None:
        return value
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
    elif isinstance(default, int):
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(default, float):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif isinstance(default, str):
        # a string default may stand for "a name or a number" (e.g. sigma: median | 0.5);
        # the method's check_config decides which names and numbers it accepts
        if isinstance(value, (str, int, float)) and not isinstance(value, bool):
            return value
    elif isinstance(default, list):
        if isinstance(value, list):
            return value
    elif isinstance(default, dict):
        if isinstance(value, dict):
            return value
    else:
        return value
    raise UserError(f"--set {key}={value!r}: expected {type(default).__name__} (default {default!r})")


# YAML 1.1 reads "3e-4" (no dot) as a string; a user typing it means the number
_SCIENTIFIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _parse_value(text: str) -> Any:
    """A `--set` value as YAML reads it, with scientific notation read as a float."""
    if _SCIENTIFIC.fullmatch(text.strip()):
        return float(text)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_overrides(method: str, pairs: list[str]) -> tuple[tuple[str, Any], ...]:
    """`["lr=3e-4", "H=20"]` -> sorted, type-checked ((key, value), ...)."""
    defaults = default_config(method)
    parsed: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise UserError(f"--set {pair!r}: expected key=value")
        key, text = pair.split("=", 1)
        key = key.strip()
        if key not in defaults and key in renamed_keys(method):
            raise UserError(f"--set {key}: renamed for method {method!r}, use {renamed_keys(method)[key]}")
        if key not in defaults:
            raise UserError(f"--set {key}: unknown key for method {method!r} (valid: {', '.join(sorted(defaults))}){did_you_mean(key, defaults)}")
        value = _coerce(key, _parse_value(text), defaults[key])
        if isinstance(value, float) and not math.isfinite(value):
            raise UserError(f"--set {key}={text.strip()}: expected a finite number (default {defaults[key]!r})")
        parsed[key] = value
    return tuple(sorted(parsed.items()))


def resolve_config(method: str, task: str, budget: str, overrides: tuple[tuple[str, Any], ...]) -> dict[str, Any]:
    """defaults <- tasks[task] <- budgets[section] <- overrides (later wins), over the base chain;
    the section is the budget's own name or the profile its `method_configs` names (medium_long: medium)."""
    from harness.protocol.budget import load_budgets

    profile = load_budgets().get(budget)
    budget = profile.config_section if profile is not None else budget
    config: dict[str, Any] = {}
    layers = _layers(method)
    for layer in layers:
        config.update(layer.get("defaults") or {})
    for layer in layers:
        config.update((layer.get("tasks") or {}).get(task) or {})
    for layer in layers:
        config.update((layer.get("budgets") or {}).get(budget) or {})
    config.update(dict(overrides))
    return config


def require(cfg: dict[str, Any], key: str, ok: bool, valid: str) -> None:
    """Raise the one-line UserError for a method config value that fails its check `ok`."""
    if not ok:
        raise UserError(f"method config: {key}={cfg.get(key)!r} is invalid (valid: {valid})")


def is_number(value: Any) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def require_number(cfg: dict[str, Any], key: str, low: float, high: float = math.inf, *, low_open: bool = False, high_open: bool = False) -> None:
    """`cfg[key]` is a finite number between low and high (each end included unless *_open)."""
    value = cfg.get(key)
    above = is_number(value) and (value > low if low_open else value >= low)
    below = is_number(value) and (value < high if high_open else value <= high)
    if math.isinf(low) and math.isinf(high):
        valid = "a finite number"
    elif math.isinf(high):
        valid = f"a finite number {'>' if low_open else '>='} {low:g}"
    else:
        valid = f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    require(cfg, key, above and below, valid)


def require_int(cfg: dict[str, Any], key: str, low: int) -> None:
    """`cfg[key]` is an int (not a bool) >= low."""
    value = cfg.get(key)
    require(cfg, key, isinstance(value, int) and not isinstance(value, bool) and value >= low, f"an integer >= {low}")
