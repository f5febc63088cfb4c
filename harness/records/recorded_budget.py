"""A run folder's recorded budget (config.json's `budget`) against the budget it would resume
under or stand for now. A finished or resumable run made under other protocol fields — a
profile edited in budgets.yaml, or a task's calibration (`Task.budget_overrides`) added or
changed — is refused in one line instead of being skipped as done or continued, since its
records would then sit beside new runs as if they shared a protocol. Fields a record predates
(added to `Budget` since) are not compared; neither are the profile's name and `extra`."""

from __future__ import annotations

from typing import Any

from harness.errors import UserError
from harness.protocol.budget import Budget
from harness.records.store import RunFolder


def field_differences(first: dict[str, Any], second: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """(field, first's value, second's) for each protocol field both record and that differs."""
    keys = sorted((set(first) & set(second)) - {"name", "extra"})
    return [(key, first[key], second[key]) for key in keys if first[key] != second[key]]


def budget_changes(recorded: dict[str, Any] | None, budget: Budget) -> list[str]:
    """'field recorded -> now' for each protocol field that differs (empty: the same protocol)."""
    if not isinstance(recorded, dict):
        return []
    return [f"{key} {then!r} recorded, {now!r} now" for key, then, now in field_differences(recorded, budget.to_dict())]


def check_recorded_budget(folder: RunFolder, run_id: str, budget: Budget) -> None:
    config = folder.read_json(folder.config_file) or {}
    changes = budget_changes(config.get("budget"), budget)
    if changes:
        raise UserError(
            f"run {run_id} was recorded under other {budget.name!r} budget fields ({'; '.join(changes)}): "
            "move its folder out of the results folder (or use another --results) to run it under today's"
        )
