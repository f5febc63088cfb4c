"""Registries of methods, tasks and benchmarks; discovery by importing `methods`, `tasks` and `benchmarks`
(by name: no harness module imports them) and the plugins of harness/plugins.py.

`methods/` and `tasks/` never import each other: they meet here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, TypeVar

from harness.errors import UserError, unknown_choice
from harness.plugins import default_imports, import_modules

T = TypeVar("T")

_METHODS: dict[str, Any] = {}
_TASKS: dict[str, Any] = {}
_BENCHMARKS: dict[str, Callable[..., Any]] = {}
_discovered = False


def _register(table: dict[str, Any], kind: str, name: str) -> Callable[[T], T]:
    def decorator(obj: T) -> T:
        if name in table and table[name] is not obj:
            raise ValueError(f"{kind} {name!r} registered twice")
        table[name] = obj
        return obj

    return decorator


def register_method(name: str) -> Callable[[T], T]:
    """Register a method: a class with a `train(ctx)` method (see harness.method_api)."""
    return _register(_METHODS, "method", name)


def register_task(name: str) -> Callable[[T], T]:
    """Register a task: a harness.task_api.Task subclass. The decorator sets the class's `name`,
    so the name is written once (a class that sets another name itself is an error)."""

    def decorator(obj: T) -> T:
        if isinstance(obj, type):
            own = obj.__dict__.get("name")
            if own is not None and own != name:
                raise ValueError(f"task class {obj.__name__} names itself {own!r} but is registered as {name!r}")
            obj.name = name  # type: ignore[attr-defined]
        return _register(_TASKS, "task", name)(obj)

    return decorator


def register_benchmark(name: str) -> Callable[[T], T]:
    """Register a benchmark callable run by `harness bench NAME`."""
    return _register(_BENCHMARKS, "benchmark", name)


def discover() -> None:
    """Import the `methods`, `tasks` and `benchmarks` packages so that every module registers itself."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    for package in ("methods", "tasks", "benchmarks"):
        importlib.import_module(package)
    import_modules(default_imports())  # plugins ($HARNESS_IMPORTS), as every worker imports them


def method_names() -> list[str]:
    discover()
    return sorted(_METHODS)


def task_names() -> list[str]:
    discover()
    return sorted(_TASKS)


def benchmark_names() -> list[str]:
    discover()
    return sorted(_BENCHMARKS)


def get_method(name: str) -> Any:
    discover()
    if name not in _METHODS:
        raise unknown_choice("method", name, _METHODS)
    return _METHODS[name]


def get_task(name: str) -> Any:
    """The task *instance* registered under `name`."""
    discover()
    if name not in _TASKS:
        raise unknown_choice("task", name, _TASKS)
    entry = _TASKS[name]
    return entry() if isinstance(entry, type) else entry


def task_name_for_obs_mode(name: str, obs_mode: str | None) -> str:
    """The registered task that gives task `name` in observation mode `obs_mode` (None: `name`)."""
    task = get_task(name)
    if obs_mode is None:
        return name
    modes = task.obs_modes()
    if obs_mode not in modes:
        raise UserError(f"task {name!r} has no observation mode {obs_mode!r} (valid: {', '.join(sorted(modes))})")
    return modes[obs_mode]


def get_benchmark(name: str) -> Callable[..., Any]:
    discover()
    if name not in _BENCHMARKS:
        raise unknown_choice("benchmark", name, _BENCHMARKS)
    return _BENCHMARKS[name]
