"""Append-only CSV record files (eval.csv, train.csv, selection.csv) that can be cut back.

Each row is flushed as it is written. A checkpoint stores every log's row count; resuming cuts
each log back to that count, so a resumed run ends with the same rows as an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any


class CsvLog:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.columns: list[str] | None = None
        self.rows = 0
        if path.exists() and path.stat().st_size > 0:
            with path.open(newline="") as handle:
                reader = csv.reader(handle)
                self.columns = next(reader, None)
                self.rows = sum(1 for _ in reader)

    def append(self, row: dict[str, Any]) -> None:
        if self.columns is None:
            self.columns = list(row)
            self._write_line(self.columns, mode="w")
        new = [c for c in row if c not in self.columns]
        if new:
            self._widen(new)
        self._write_line([_cell(row.get(c, "")) for c in self.columns], mode="a")
        self.rows += 1

    def _write_line(self, values: list[Any], mode: str) -> None:
        buffer = io.StringIO()
        csv.writer(buffer).writerow(values)
        with self.path.open(mode, newline="") as handle:
            handle.write(buffer.getvalue())
            handle.flush()
            os.fsync(handle.fileno())

    def _widen(self, new: list[str]) -> None:
        """A row brought new columns: rewrite the file with them appended (old rows blank)."""
        assert self.columns is not None
        with self.path.open(newline="") as handle:
            old = list(csv.reader(handle))[1:]
        self.columns = self.columns + new
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(self.columns)
        for values in old:
            writer.writerow(values + [""] * len(new))
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(buffer.getvalue())
        os.replace(tmp, self.path)

    def truncate(self, rows: int) -> None:
        """Keep the header and the first `rows` data rows."""
        if self.rows <= rows or self.columns is None:
            return
        with self.path.open(newline="") as handle:
            lines = handle.readlines()
        keep = "".join(lines[: rows + 1])
        with self.path.open("w", newline="") as handle:
            handle.write(keep)
        self.rows = rows


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return repr(value)
    return value
