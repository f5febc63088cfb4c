"""Job outcomes: what became of each job of a grid (done / failed with reason / skipped /
interrupted / not started), the table that ends `harness run`, and the job-level progress bar."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rich.console import RenderableType
from rich.markup import escape
from rich.table import Table

from harness.console.progress import progress_bar
from harness.console.tables import name_table
from harness.protocol.spec import RunSpec
from harness.records.store import DONE, NEW, RUNNING, RunStore

DONE_NOW, SKIPPED, FAILED, INTERRUPTED, NOT_STARTED = "done", "skipped", "failed", "interrupted", "not started"
STATES = (DONE_NOW, SKIPPED, FAILED, INTERRUPTED, NOT_STARTED)


@dataclass
class JobOutcome:
    """One job's result, as a launcher reports it (plain data: it crosses process boundaries)."""

    run_id: str
    state: str  # one of STATES
    reason: str = ""
    folder: str = ""
    final_success_once: float | None = None
    wall_s: float | None = None
    host: str = ""
    pid: int | None = None
    launcher: str = ""
    attempts: int = 1
    device: str = ""  # cpu / cuda: what the run resolved --device to ("" when it never started)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> JobOutcome:
        return cls(**{k: v for k, v in data.items() if k in cls.__dataclass_fields__})


class LaunchInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) stopped a launch; `outcomes` says what became of every job."""

    def __init__(self, outcomes: list[JobOutcome], message: str = "interrupted") -> None:
        super().__init__(message)
        self.outcomes = outcomes
        self.message = message


def outcome_from_folder(spec: RunSpec, results: Path | str, launcher: str, reason: str = "") -> JobOutcome:
    """What the run folder says about a job whose launcher gave no answer (killed, interrupted)."""
    folder = RunStore(results).folder(spec)
    state = folder.state()
    status = folder.status()
    segments = status.get("segments") if isinstance(status.get("segments"), list) else []
    device = str(segments[-1].get("device", "")) if segments and isinstance(segments[-1], dict) else ""
    if state == DONE:
        summary = folder.read_json(folder.summary_file) or {}
        return JobOutcome(spec.run_id, DONE_NOW, "", str(folder.path), summary.get("final_success_once"), summary.get("wall_s"), status.get("host", ""), status.get("pid"), launcher, device=device)
    if state == NEW:
        return JobOutcome(spec.run_id, NOT_STARTED, reason or "not started", str(folder.path), launcher=launcher)
    if state == RUNNING:
        return JobOutcome(spec.run_id, INTERRUPTED, reason or "still running in a process the launcher lost track of", str(folder.path), launcher=launcher)
    resumable = "resumes from its last checkpoint" if folder.last_checkpoint.exists() or folder.backup_checkpoint.exists() else "restarts (no checkpoint yet)"
    detail = reason or status.get("reason") or "stopped"
    return JobOutcome(spec.run_id, INTERRUPTED, f"{detail}; {resumable}", str(folder.path), host=status.get("host", ""), pid=status.get("pid"), launcher=launcher, device=device)


def count_states(outcomes: Iterable[JobOutcome]) -> dict[str, int]:
    counts = dict.fromkeys(STATES, 0)
    for outcome in outcomes:
        counts[outcome.state] = counts.get(outcome.state, 0) + 1
    return counts


def exit_code(outcomes: Iterable[JobOutcome]) -> int:
    """0 when nothing failed, 1 when some job failed (interrupted runs are reported by the caller)."""
    return 1 if any(o.state == FAILED for o in outcomes) else 0


def _fmt(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _results_root(outcome: JobOutcome) -> Path | None:
    depth = len(Path(outcome.run_id).parts)
    folder = Path(outcome.folder) if outcome.folder else None
    if folder is None or len(folder.parts) <= depth:
        return None
    return folder.parents[depth - 1]


def records_line(outcomes: list[JobOutcome]) -> str:
    """Where the records went, as a real path: the run folder of a single job, else the root."""
    if len(outcomes) == 1 and outcomes[0].folder:
        return f"records in {outcomes[0].folder}"
    roots = {_results_root(o) for o in outcomes} - {None}
    return f"records in {roots.pop()} (one folder per run id)" if len(roots) == 1 else ""


def outcomes_table(outcomes: list[JobOutcome], title: str | None = None, width: int = 80) -> RenderableType:
    counts = count_states(outcomes)
    summary = ", ".join(f"{n} {state}" for state, n in counts.items() if n)
    style = {DONE_NOW: "green", SKIPPED: "cyan", FAILED: "red", INTERRUPTED: "yellow", NOT_STARTED: "yellow"}
    rows = []
    for o in outcomes:
        ran_on = f"{o.launcher}:{o.host}" if o.host else o.launcher
        rows.append([escape(o.run_id), f"[{style.get(o.state, '')}]{o.state}[/]", _fmt(o.final_success_once, 2), _fmt(o.wall_s, 1), o.device or "-", escape(ran_on), escape(o.reason)])
    return name_table(title or f"{len(outcomes)} job(s): {summary}", "run id", ("outcome", "final success_once", "wall s", "device", "ran on", "reason"), rows, width, whole=("outcome", "device", "ran on"))


def resumable_table(outcomes: list[JobOutcome]) -> Table:
    table = Table(title="stopped: these jobs resume when the same command is run again (finished runs are skipped)")
    for col in ("run id", "state", "detail"):
        table.add_column(col, overflow="fold")
    for o in outcomes:
        if o.state in (INTERRUPTED, NOT_STARTED):
            table.add_row(o.run_id, o.state, o.reason)
    return table


class JobProgress:
    """The parent's job-level progress bar (ETA over jobs), fed with outcomes as they arrive."""

    def __init__(self, progress: Any, task_id: Any) -> None:
        self._progress = progress
        self._task = task_id
        self._outcomes: list[JobOutcome] = []

    def add(self, outcome: JobOutcome) -> None:
        self._outcomes.append(outcome)
        counts = count_states(self._outcomes)
        info = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        self._progress.update(self._task, advance=1, info=info)

    def advance(self, n: int = 1) -> None:
        if n:
            self._progress.update(self._task, advance=n)

    def note(self, info: str) -> None:
        self._progress.update(self._task, info=info)


@contextmanager
def job_progress(total: int, label: str, visible: bool = True) -> Iterator[JobProgress]:
    with progress_bar() as progress:
        task_id = progress.add_task(label, total=max(total, 1), info="starting", visible=visible)
        yield JobProgress(progress, task_id)
