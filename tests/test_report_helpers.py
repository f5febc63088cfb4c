"""Synthetic run records for the report tests, written through the store API (RunStore,
RunFolder.write_status, CsvLog, write_json_atomic), with known answers. Also a few checks of
the helpers themselves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.protocol.spec import RunSpec
from harness.records.atomic_files import write_json_atomic
from harness.records.csv_log import CsvLog
from harness.records.store import DONE, RunFolder, RunStore

EVAL_POINTS = (0, 1500, 3000)


def write_run(
    results: Path,
    method: str,
    task: str,
    seed: int,
    curve: tuple[float, ...] | list[float],
    *,
    budget: str = "quick",
    overrides: dict | None = None,
    selection: list[dict] | None = None,
    config: dict | None = None,
    commit: str = "0123456789abcdef",
    points: tuple[int, ...] = EVAL_POINTS,
    state: str = "done",
    eval_columns: dict | None = None,
    summary: dict | None = None,
    budget_fields: dict | None = None,
    horizon: int | None = None,
) -> RunFolder:
    """One run record: spec.json, config.json, status.json, eval.csv (success_once = curve at
    `points`; `eval_columns` adds to or replaces columns of every row), selection.csv (rows given),
    summary.json (final_success_once = curve[-1], and `summary`'s keys); config.json's budget is
    the profile's name and `budget_fields`, and the run's `horizon` when given."""
    spec = RunSpec(method, task, seed, budget, tuple(sorted((overrides or {}).items())))
    folder = RunStore(results).folder(spec)
    folder.path.mkdir(parents=True, exist_ok=True)
    write_json_atomic(folder.spec_file, spec.to_dict())
    write_json_atomic(folder.config_file, {"config": dict(config or {}), "budget": {"name": budget, **(budget_fields or {})}} | ({"horizon": horizon} if horizon is not None else {}))
    folder.write_status(state="running", git_commit=commit, command="harness run (synthetic)")
    evals = CsvLog(folder.csv("eval"))
    for steps, success in zip(points, curve, strict=True):
        evals.append(
            {
                "env_steps": steps,
                "env_steps_actual": steps,
                "phase": "offline" if steps == 0 else "online",
                "success_once": float(success),
                "success_at_end": float(success) / 2,
                "return": 10.0 * success,
                "length": 50.0,
                "wall_s": 1.0,
            }
            | dict(eval_columns or {})
        )
    if selection:
        log = CsvLog(folder.csv("selection"))
        for row in selection:
            log.append(row)
    if state == "done":
        write_json_atomic(folder.summary_file, {"headline": "final_success_once", "final_success_once": float(curve[-1]), "evaluations": len(points)} | dict(summary or {}))
        folder.write_status(state="done")
    else:
        folder.write_status(state=state)
    return folder


def selection_rows(redundancy: list[float], diversity: list[float], offline: tuple[float, float] | None = (0.9, 0.1)) -> list[dict]:
    """selection.csv rows: one offline row (env_steps 0, ignored by the report) then online refreshes."""
    rows = []
    if offline is not None:
        rows.append({"env_steps": 0, "wall_s": 0.1, "phase": "offline", "redundancy": offline[0], "diversity": offline[1]})
    for i, (r, d) in enumerate(zip(redundancy, diversity, strict=True)):
        rows.append({"env_steps": 500 * (i + 1), "wall_s": 1.0 + i, "phase": "online", "redundancy": r, "diversity": d})
    return rows


def test_helper_writes_a_finished_record(tmp_path):
    folder = write_run(tmp_path, "e2dt", "nut_assembly", 3, (0.1, 0.3, 0.5), selection=selection_rows([0.1, 0.2], [0.8, 0.9]))
    assert folder.state() == DONE
    assert [f.path for f in RunStore(tmp_path).finished()] == [folder.path]
    unfinished = write_run(tmp_path, "e2dt", "nut_assembly", 4, (0.1, 0.3, 0.5), state="failed")
    assert unfinished.state() != DONE
    assert np.isclose(float((folder.path / "eval.csv").read_text().splitlines()[-1].split(",")[3]), 0.5)
