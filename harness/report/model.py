"""The report being assembled: options, the files it will write, the index entries, the rows of
results.csv, and the per-(method, task) statistics shared by several tables."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from harness.report.statistics import DEFAULT_REPS, Estimate, task_estimates
from harness.report.tables import Table, render_latex, render_markdown


@dataclass
class ReportOptions:
    results: Path = Path("results")
    out: Path = Path("reports")
    tasks: list[str] | None = None
    methods: list[str] | None = None
    budget: str | None = None
    compare_paper: bool = False
    threshold: float = 0.5
    expected_seeds: int = 5
    reps: int = DEFAULT_REPS
    paper_values: Path | None = None
    reference_curves: Path | None = None  # published learning curves to draw beside ours (reference_curves.py)
    learning_verdicts: Path | None = None  # None: the checkout's reports/credibility/verdicts.yaml, when it exists (learning_verdicts.py)
    variants: bool = False  # every --set variant as a row of its own (method[key=value]) in the main tables


@dataclass
class Entry:
    """One table or figure of the index page."""

    section: str
    title: str
    sentence: str
    markdown: str = ""  # tables: their Markdown, embedded in the index
    files: list[str] = field(default_factory=list)  # paths relative to the output folder


@dataclass
class Report:
    files: dict[str, bytes] = field(default_factory=dict)  # relative path -> bytes
    entries: list[Entry] = field(default_factory=list)
    rows: list[dict[str, object]] = field(default_factory=list)  # results.csv
    notes: list[str] = field(default_factory=list)  # index-level sentences (what was skipped and why)
    skipped: list[str] = field(default_factory=list)  # "folder: why" for every run folder left out (printed by the CLI)

    def result(self, item: str, task: str, method: str, metric: str, est: Estimate | None = None, *, value: float | None = None, n: int | None = None, versus: str = "", x: float | str = "") -> None:
        if est is not None:
            value, low, high, n = est.value, est.low, est.high, est.n
        else:
            low = high = math.nan
        self.rows.append(
            {"item": item, "task": task, "method": method, "versus": versus, "metric": metric, "x": x, "value": value, "ci_low": low, "ci_high": high, "n_seeds": n if n is not None else ""}
        )

    def table(self, section: str, table: Table, sentence: str, extra: dict[str, bytes] | None = None) -> None:
        """The table as Markdown and LaTeX; `extra`: further files of its entry (e.g. its per-seed CSV)."""
        md = render_markdown(table)
        self.files[f"tables/{table.key}.md"] = md.encode()
        self.files[f"tables/{table.key}.tex"] = render_latex(table).encode()
        self.files.update(extra or {})
        self.entries.append(Entry(section, table.title, sentence, md, [f"tables/{table.key}.md", f"tables/{table.key}.tex", *(extra or {})]))

    def figure(self, section: str, key: str, title: str, sentence: str, rendered: tuple[bytes, bytes]) -> None:
        png, pdf = rendered
        self.files[f"figures/{key}.png"] = png
        self.files[f"figures/{key}.pdf"] = pdf
        self.entries.append(Entry(section, title, sentence, "", [f"figures/{key}.png", f"figures/{key}.pdf"]))


def success_scores(runs: pd.DataFrame) -> dict[tuple[str, str], pd.Series]:
    """(method, task) -> final success (fraction) indexed by seed, sorted by seed."""
    out = {}
    for (method, task), group in runs.groupby(["method", "task"], sort=True):
        out[(str(method), str(task))] = group.set_index("seed")["final_success"].sort_index()
    return out


def variant_scores(runs: pd.DataFrame) -> dict[tuple[str, str], pd.Series]:
    """("method:variant", task) -> final success of a method's other deployable policy (records'
    `variants`, e.g. skilltree:distilled) indexed by seed, sorted by seed."""
    rows = [(f"{m}:{name}", t, seed, value) for m, t, seed, text in zip(runs["method"], runs["task"], runs["seed"], runs["variants"], strict=True) for name, value in json.loads(text or "{}").items()]
    frame = pd.DataFrame(rows, columns=["method", "task", "seed", "final_success"])
    return success_scores(frame)


class TaskStats:
    """(mean, IQM) of final success (%) per (method, task), each from one rliable call, cached."""

    def __init__(self, scores: dict[tuple[str, str], pd.Series], reps: int) -> None:
        self.scores, self.reps = scores, reps
        self._cache: dict[tuple[str, str], tuple[Estimate, Estimate] | None] = {}

    def _get(self, method: str, task: str) -> tuple[Estimate, Estimate] | None:
        key = (method, task)
        if key not in self._cache:
            values = self.scores.get(key)
            self._cache[key] = task_estimates(values.to_numpy(dtype=float) * 100, self.reps) if values is not None else None
        return self._cache[key]

    def mean(self, method: str, task: str) -> Estimate | None:
        both = self._get(method, task)
        return both[0] if both else None

    def iqm(self, method: str, task: str) -> Estimate | None:
        both = self._get(method, task)
        return both[1] if both else None


def format_seeds(seeds: list[int]) -> str:
    if not seeds:
        return ""
    if seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(str(s) for s in seeds)
