"""The `harness status` command (the reading and the tables are in harness/records/status.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console, RenderableType
from rich.markup import escape
from rich.table import Table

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
    from harness.errors import unknown_choice
    from harness.protocol.budget import load_budgets
    from harness.records.status import FLAT_HEADERS, GROUP_HEADERS, collect, flat_rows, group_rows, total_line
    from harness.records.status import as_json as runs_json
    from harness.registry import get_method, get_task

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
    if runs and all_:
        console.print(_table(f"runs in {results}", "run id", FLAT_HEADERS, flat_rows(runs), console.width))
    elif runs:
        console.print(_table(f"runs in {results} (--all: one row per run)", "budget/method/task", GROUP_HEADERS, group_rows(runs), console.width))
    console.print(total_line(runs), highlight=False)


def _table(title: str, name_header: str, headers: tuple[str, ...], rows: list[list[str]], width: int) -> RenderableType:
    """A borderless table when every cell fits on one line within `width`; else one block per row."""
    from harness.console.tables import name_table

    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate((name_header, *headers))]
    escaped = [[escape(c) for c in row] for row in rows]
    if sum(widths) + 2 * len(widths) > width:
        return name_table(title, name_header, headers, escaped, width=0)  # width 0: the stacked form
    table = Table(title=title, box=None, padding=(0, 1), pad_edge=False, header_style="bold underline")
    for header in (name_header, *headers):
        table.add_column(header, no_wrap=True)
    for row in escaped:
        table.add_row(*row)
    return table
