"""Tables for an 80-column terminal or a log file: names are never cut. A name column does not
wrap; other columns wrap at spaces; a table whose names leave too little room for the rest is
shown as one block per row instead (`stacked`)."""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Group, RenderableType
from rich.table import Table
from rich.text import Text

ROOM_FOR_OTHER_COLUMNS = 50  # below this many columns beside the names (or what the headers need), rows are stacked


def name_table(title: str, name_header: str, headers: Sequence[str], rows: Sequence[Sequence[str]], width: int, whole: Sequence[str] = ()) -> RenderableType:
    """A table whose first column holds names (run ids, task names): whole, on one line. When
    the longest name leaves fewer than ROOM_FOR_OTHER_COLUMNS columns, each row becomes a name
    line followed by `header: value` pairs on an indented line. Columns named in `whole` (other
    names) do not wrap either."""
    longest = max([len(name_header)] + [len(Text.from_markup(r[0]).plain) for r in rows])
    room = min(ROOM_FOR_OTHER_COLUMNS, sum(len(h) + 3 for h in headers))
    if width - longest - 4 < room:
        lines: list[RenderableType] = [Text(title, style="italic")]
        for name, *values in rows:
            lines.append(Text.from_markup(name))
            pairs = ", ".join(f"{h}: {v}" for h, v in zip(headers, values, strict=True) if Text.from_markup(v).plain)
            lines.append(Text.from_markup("    " + pairs))
        return Group(*lines)
    table = Table(title=title)
    table.add_column(name_header, no_wrap=True)
    for header in headers:
        table.add_column(header, no_wrap=header in whole, overflow="fold")
    for row in rows:
        table.add_row(*row)
    return table


def transposed_table(title: str, row_header: str, columns: Sequence[str], rows: dict[str, Sequence[str]]) -> Table:
    """Many long headers over few rows (budget profiles): the headers become the first column
    (no outer border, so that six profiles fit 80 columns)."""
    table = Table(title=title, show_edge=False)
    table.add_column(row_header, no_wrap=True)
    for column in columns:
        table.add_column(column, justify="right", no_wrap=True)
    for name, values in rows.items():
        table.add_row(name, *values)
    return table
