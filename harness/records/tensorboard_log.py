"""TensorBoard scalars of every run, written by the harness (TrainContext), not by the methods.

Each eval.csv, train.csv and selection.csv row becomes scalars `eval/<column>`, `train/<column>`,
`selection/<column>` (numeric columns only) in `<run>/tensorboard/harness/`, so one
`tensorboard --logdir results` shows every run of a grid. The x-axis: evaluations at their
`env_steps` (the protocol's axis); train and selection rows at the run's progress, offline
gradient steps done plus online env steps done, with `time/wall_s` and `time/env_steps` beside
them. A resumed run adds a new event file; TensorBoard shows the rows after the checkpoint twice
where the first attempt had written them too (the CSV records stay exact). SB3's own logs
(her, sac) stay in `<run>/tensorboard/`.

tensorboard's event-file writer is used directly (a lighter import than
torch.utils.tensorboard); nothing is imported or written until the first row.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

SUBDIR = ("tensorboard", "harness")


def event_dir(run_folder: Path) -> Path:
    return run_folder.joinpath(*SUBDIR)


def _scalar(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, int | float):
        return float(value) if math.isfinite(float(value)) else None
    return None


class ScalarWriter:
    """Scalars of a run's record rows, into one event file per process."""

    def __init__(self, run_folder: Path) -> None:
        self.directory = event_dir(run_folder)
        self._writer: Any = None

    def write_row(self, prefix: str, row: dict[str, Any], step: int) -> None:
        values = {f"{prefix}/{key}": v for key, value in row.items() if (v := _scalar(value)) is not None}
        if values:
            self.write(values, step)

    def write(self, values: dict[str, float], step: int) -> None:
        from tensorboard.compat.proto.event_pb2 import Event
        from tensorboard.compat.proto.summary_pb2 import Summary

        if self._writer is None:
            from tensorboard.summary.writer.event_file_writer import EventFileWriter

            self.directory.mkdir(parents=True, exist_ok=True)
            self._writer = EventFileWriter(str(self.directory))
        summary = Summary(value=[Summary.Value(tag=tag, simple_value=value) for tag, value in values.items()])
        self._writer.add_event(Event(wall_time=time.time(), step=int(step), summary=summary))
        self._writer.flush()

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
