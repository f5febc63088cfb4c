"""The modules a harness process imports beyond `methods`, `tasks` and `benchmarks`: plugins that
register more methods, tasks or benchmarks (`$HARNESS_IMPORTS`, comma-separated, e.g.
`tests.toy_task`), and a job file's own `imports` list. The one home of that list: discovery
(harness/registry.py) and every job (harness/launch/job_file.py, the sweep workers) read it here.

A job file is data, not code (issue #30): the modules its `imports` names must be ones the
launching process imports itself (`check_job_imports`): the process's own $HARNESS_IMPORTS, or
the list a launcher hands its workers in memory, or a module already imported (importing it again
runs nothing). A job file cannot make a worker import a module from its current directory.

A name the layout of issue #29 moved still imports, for one release, as its new module with a
DeprecationWarning (`MOVED_MODULES`), so job files and `$HARNESS_IMPORTS` written before keep working.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings

from harness.errors import UserError

# old module -> new module (issue #29: tasks/ by family, harness/ by concern, benchmarks/ without "bench_")
MOVED_MODULES = {
    **{f"harness.{m}": f"harness.protocol.{m}" for m in ("budget", "spec", "episode_end", "evaluation", "vector_evaluation", "quality_levels", "determinism", "rng_state", "device_options")},
    **{f"harness.{m}": f"harness.records.{m}" for m in ("store", "atomic_files", "csv_log", "tensorboard_log", "device_segments", "git_info", "simulator_log", "writable")},
    "harness.run_status": "harness.records.status",
    "harness.run_status_cli": "harness.records.cli",
    "harness.record_export": "harness.records.export",
    "harness.offline_logs": "harness.logs.cache",
    "harness.robomimic_hdf5": "harness.logs.robomimic_hdf5",
    "harness.cli_usage": "harness.console.usage",
    "harness.console_tables": "harness.console.tables",
    "harness.progress": "harness.console.progress",
    "harness.reference_context": "harness.report.reference_context",
    **{f"tasks.robosuite_{m}": f"tasks.robosuite.{m}" for m in ("env", "goals", "primitives", "replay", "tasks")},
    "tasks.stages": "tasks.robosuite.stages",
    "tasks.experts": "tasks.robosuite.experts",
    **{f"tasks.experts.{m}": f"tasks.robosuite.experts.{m}" for m in ("block_stack", "door_open", "grasping", "lift", "motion", "nut_assembly", "pick_place")},
    **{f"tasks.maniskill_{m}": f"tasks.maniskill.{m}" for m in ("env", "stages", "stages_batched", "tasks", "vector_env")},
    **{f"tasks.experts.maniskill_{m}": f"tasks.maniskill.experts.{m}" for m in ("motion", "peg", "pick", "stack", "valve")},
    **{f"tasks.mycobot_{m}": f"tasks.mycobot.{m}" for m in ("arm", "camera", "config", "env", "logic")},
    "tasks.real_tasks": "tasks.mycobot.tasks",
    "tasks.experts.mycobot_waypoints": "tasks.mycobot.expert",
    **{f"tasks.twin_{m}": f"tasks.twin.{m}" for m in ("camera", "env", "model", "tasks")},
    "tasks.experts.twin_target_grasp": "tasks.twin.experts",
    **{f"benchmarks.bench_{m}": f"benchmarks.{m}" for m in ("dpp", "sampler", "encoder", "synther")},
    "benchmarks.bench_eval": "benchmarks.evaluation",
    "benchmarks.exploration_gap": "benchmarks.exploration",
}


def default_imports() -> list[str]:
    """Extra modules every worker imports before running (plugins): $HARNESS_IMPORTS, comma-separated."""
    return [m.strip() for m in os.environ.get("HARNESS_IMPORTS", "").split(",") if m.strip()]


def check_job_imports(imports: list[str], source: str, allowed: list[str] | None = None) -> None:
    """Raises UserError unless every module in `imports` (a job file's, from `source`) is in
    `allowed` (default: this process's $HARNESS_IMPORTS) or already imported in this process."""
    allowed = default_imports() if allowed is None else list(allowed)
    permitted = set(allowed) | {MOVED_MODULES.get(name, name) for name in allowed}
    for name in imports:
        if name not in permitted and MOVED_MODULES.get(name, name) not in sys.modules:
            valid = ", ".join(sorted(permitted)) or "none: $HARNESS_IMPORTS is empty"
            raise UserError(f"{source}: imports {name!r}, which the launching process does not import (valid: {valid}); a job file may name only modules of the launcher's $HARNESS_IMPORTS")


def import_modules(modules: list[str]) -> None:
    for name in modules:
        if name in MOVED_MODULES:
            warnings.warn(f"module {name!r} moved to {MOVED_MODULES[name]!r} (job imports / $HARNESS_IMPORTS): importing that", DeprecationWarning, stacklevel=2)
            name = MOVED_MODULES[name]
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise UserError(f"cannot import {name!r} (from the job's imports / $HARNESS_IMPORTS): {exc}") from None
