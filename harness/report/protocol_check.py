"""One protocol per comparison. The runs a report sets side by side on a task must have run under
the same budget fields (config.json `budget`: the profile as the task calibrates it, e.g. its
number of logs or offline steps). A results folder holding runs of one profile name from before
and after a calibration, or from an edited budgets.yaml, would otherwise be pooled into one table
cell as if they were seeds of one experiment; the report refuses it in one line naming two such
runs and the fields that differ. Fields a record predates are not compared (as `harness run`
does when it resumes: harness/records/recorded_budget.py); records without a budget are not
checked."""

from __future__ import annotations

from typing import Any

import pandas as pd

from harness.errors import UserError
from harness.records.recorded_budget import field_differences


def check_one_protocol_per_task(runs: pd.DataFrame, budgets: dict[str, dict[str, Any]], budget: str) -> None:
    for task, group in runs.groupby("task", sort=True):
        seen: list[tuple[str, dict[str, Any]]] = []  # one run per distinct recorded budget
        for run_id in group["run_id"]:
            recorded = budgets.get(run_id)
            if recorded is None:
                continue
            for other_id, other in seen:
                differences = field_differences(other, recorded)
                if differences:
                    fields = "; ".join(f"{key} {a!r} vs {b!r}" for key, a, b in differences)
                    raise UserError(
                        f"{task}: runs {other_id} and {run_id} ran under different {budget!r} budget fields ({fields}); "
                        "a report compares runs of one protocol: report them from separate results folders"
                    )
            if all(recorded != other for _, other in seen):
                seen.append((run_id, recorded))
