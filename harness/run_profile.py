"""Where a run's wall time goes: `harness run --profile` (or `harness bench run`).

The harness and the methods mark the parts of a run with `with section(KEY):`. While no
profile is active (every run without --profile) a section is a shared no-op context, so the
marks cost one function call. While one is active, each section's *exclusive* time is summed:
a section nested inside another (a sampler refresh inside an online update, the simulator
inside an evaluation) is taken out of its parent, so the rows add up to the run's wall time,
with whatever no section covers (set-up, progress bars, a method's own bookkeeping) in
"other". The profile is written as `profile.json` in the run folder and printed as a table.

A resumed run profiles only the part it ran in this process (`profile.json` says so).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass, field
from typing import Any

from rich.table import Table

# key -> label, in the order of the table
SECTIONS: dict[str, str] = {
    "offline_logs": "offline-log loading",
    "offline_updates": "offline updates",
    "online_env": "online env stepping: simulator",
    "online_acting": "online env stepping: policy acting",
    "online_updates": "online updates",
    "sampler_embedding": "sampler refresh: embedding",
    "sampler_scoring": "sampler refresh: scoring (uncertainty, quality)",
    "sampler_kdpp": "sampler refresh: k-DPP / selection",
    "sampler_other": "sampler refresh: other (pool, record row)",
    "eval_env": "evaluation: simulator (step, reset)",
    "eval_policy": "evaluation: policy acting",
    "eval_other": "evaluation: other (batching, metrics, env start-up)",
    "checkpoints": "checkpoints",
    "records": "record writing (CSV rows, log.txt)",
}
OTHER = "other"
_NULL = nullcontext()


@dataclass
class RunProfile:
    exclusive_s: dict[str, float] = field(default_factory=dict)
    calls: dict[str, int] = field(default_factory=dict)
    started: float = field(default_factory=time.perf_counter)
    _stack: list[list[float]] = field(default_factory=list)  # [start, time spent in children]

    @contextmanager
    def section(self, key: str) -> Iterator[None]:
        frame = [time.perf_counter(), 0.0]
        self._stack.append(frame)
        try:
            yield
        finally:
            elapsed = time.perf_counter() - frame[0]
            self._stack.pop()
            self.exclusive_s[key] = self.exclusive_s.get(key, 0.0) + elapsed - frame[1]
            self.calls[key] = self.calls.get(key, 0) + 1
            if self._stack:
                self._stack[-1][1] += elapsed

    def add(self, key: str, seconds: float, calls: int = 1) -> None:
        """Time measured elsewhere (the evaluator's per-step split), taken out of the enclosing section."""
        self.exclusive_s[key] = self.exclusive_s.get(key, 0.0) + seconds
        self.calls[key] = self.calls.get(key, 0) + calls
        if self._stack:
            self._stack[-1][1] += seconds

    def to_dict(self, wall_s: float | None = None, **context: Any) -> dict[str, Any]:
        total = time.perf_counter() - self.started if wall_s is None else wall_s
        rows = [{"key": k, "label": label, "seconds": round(self.exclusive_s.get(k, 0.0), 3), "calls": self.calls.get(k, 0)} for k, label in SECTIONS.items()]
        covered = sum(self.exclusive_s.get(k, 0.0) for k in SECTIONS)
        rows.append({"key": OTHER, "label": "other (set-up, progress, method bookkeeping)", "seconds": round(max(total - covered, 0.0), 3), "calls": 0})
        for row in rows:
            row["share"] = round(row["seconds"] / total, 4) if total > 0 else 0.0
        return {"format": "harness-profile/1", "wall_s": round(total, 3), "sections": rows} | context


_active: RunProfile | None = None


def section(key: str) -> AbstractContextManager[None]:
    """Time the block as `key` (one of SECTIONS) if a profile is active; otherwise do nothing."""
    if _active is None:
        return _NULL
    return _active.section(key)


def active() -> RunProfile | None:
    return _active


@contextmanager
def profiling(enabled: bool = True) -> Iterator[RunProfile | None]:
    """Make a fresh RunProfile the active one for the block (None when not `enabled`)."""
    global _active
    if not enabled:
        yield None
        return
    previous, _active = _active, RunProfile()
    try:
        yield _active
    finally:
        _active = previous


def print_profiles(console: Any, folders: list[str]) -> None:
    """Print the profile table of each run folder that has a profile.json (runs finished now)."""
    import json
    from pathlib import Path

    for folder in folders:
        path = Path(folder) / "profile.json"
        if path.exists():
            profile = json.loads(path.read_text())
            console.print(profile_table(profile, f"run profile of {profile.get('run_id', folder)}: {profile['wall_s']:.1f} s wall, eval workers {profile.get('eval_workers', 1)}"))


def profile_table(profile: dict[str, Any], title: str = "") -> Table:
    table = Table(title=title or f"run profile: {profile['wall_s']:.1f} s wall")
    for col, justify in (("part of the run", "left"), ("seconds", "right"), ("share", "right"), ("calls", "right")):
        table.add_column(col, justify=justify)  # type: ignore[arg-type]
    for row in profile["sections"]:
        if row["seconds"] > 0 or row["calls"]:
            table.add_row(row["label"], f"{row['seconds']:.1f}", f"{100 * row['share']:.1f} %", str(row["calls"] or ""))
    table.add_row("total", f"{profile['wall_s']:.1f}", "100 %", "")
    return table
