"""The `harness status` command (the reading and the tables are in harness/run_status.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape

from harness.errors import UserError


def status_command(
    results: Annotated[Path, typer.Option(help="results folder")] = Path("results"),
    budget: Annotated[str | None, typer.Option(help="only this budget profile")] = None,
    task: Annotated[str | None, typer.Option(help="only this task")] = None,
    method: Annotated[str | None, typer.Option(help="only this method")] = None,
    all_: Annotated[bool, typer.Option("--all", help="one row per run instead of one per budget/method/task")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print the runs and totals as JSON")] = False,
) -> None:
    """Where the runs under --results stand: state, env steps, last success, wall time, ETA."""
    from harness.budget import load_budgets
    from harness.console_tables import name_table
    from harness.errors import unknown_choice
    from harness.registry import get_method, get_task
    from harness.run_status import FLAT_HEADERS, GROUP_HEADERS, collect, flat_rows, group_rows, total_line
    from harness.run_status import as_json as runs_json

    if budget is not None and budget not in load_budgets():
        raise unknown_choice("budget", budget, load_budgets())
    if task is not None:
        get_task(task)
    if method is not None:
        get_method(method)
    if not results.is_dir():
        raise UserError(f"--results {results}: no such folder")
    runs = collect(results, budget=budget, task=task, method=method)
    if as_json:
        typer.echo(json.dumps(runs_json(runs), indent=1))
        return
    console = Console()
    if all_:
        rows = [[escape(c) for c in row] for row in flat_rows(runs)]
        table = name_table(f"runs in {results}", "run id", FLAT_HEADERS, rows, console.width, whole=("state",))
    else:
        rows = [[escape(c) for c in row] for row in group_rows(runs)]
        table = name_table(f"runs in {results} (--all: one row per run)", "budget/method/task", GROUP_HEADERS, rows, console.width)
    if runs:
        console.print(table)
    console.print(total_line(runs), highlight=False)
