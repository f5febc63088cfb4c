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


def budget_changes(recorded: dict[str, Any] | None, budget: Budget) -> list[str]:
    """'field recorded -> now' for each protocol field that differs (empty: the same protocol)."""
    if not isinstance(recorded, dict):
        return []
    now = budget.to_dict()
    keys = sorted((set(recorded) & set(now)) - {"name", "extra"})
    return [f"{key} {recorded[key]!r} recorded, {now[key]!r} now" for key in keys if recorded[key] != now[key]]


def check_recorded_budget(folder: RunFolder, run_id: str, budget: Budget) -> None:
    config = folder.read_json(folder.config_file) or {}
    changes = budget_changes(config.get("budget"), budget)
    if changes:
        raise UserError(
            f"run {run_id} was recorded under other {budget.name!r} budget fields ({'; '.join(changes)}): "
            "move its folder out of the results folder (or use another --results) to run it under today's"
        )
