"""Baselines not shown to learn: marked in every table and figure that names them.

A 0.00 in a table cannot be told from a bug unless the method has been shown to learn somewhere
(issue 32: reports/credibility/). `--learning-verdicts FILE` (default: the checkout's
reports/credibility/verdicts.yaml, when it exists) lists the credibility verdicts, one entry a
method:

    - method: her
      shown_to_learn: false
      why: one sentence: what its credibility run measured and why it does not learn
      see: reports/credibility/README.md

A method with `shown_to_learn: false` is labelled with a dagger (HER†) wherever the report
names it, and the index page says, for each marked method it named, why. Methods the file does
not list, or lists as shown to learn, are labelled as before.

A verdict may hold for some configurations of a method only: `when` names the config values
(config.json's resolved "config") the runs it judges had; a number's bound is written ">= x" or
"<= x":

    - method: maple
      shown_to_learn: false
      why: ...                      # every maple configuration the next entry does not cover
      see: reports/credibility/README.md
    - method: maple
      shown_to_learn: true
      when: {primitive_reward: smdp, updates_per_env_step: ">= 0.3"}
      why: ...
      see: reports/credibility/README.md

A report row (a method, or a `--variants` row of it) takes the verdict whose `when` every one of
its runs' configs meets, the one naming the most values where several do, else the method's
entry without `when`; so the same method can be marked in one row and not in another.
"""

from __future__ import annotations

import contextvars
import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from harness.errors import UserError

DEFAULT_FILE = Path(__file__).resolve().parents[2] / "reports" / "credibility" / "verdicts.yaml"
MARK = "†"
_KEYS = {"method", "shown_to_learn", "why", "see"}
_BOUNDS = (">=", "<=")


@dataclass(frozen=True)
class LearningVerdict:
    method: str
    shown_to_learn: bool
    why: str
    see: str
    when: dict[str, Any] = field(default_factory=dict)  # the config values of the runs it judges; {}: any run of the method

    def judges(self, config: dict[str, Any]) -> bool:
        """Whether a run with this resolved config is one this verdict speaks for."""
        return all(_meets(config.get(key), wanted) for key, wanted in self.when.items())


def _is_bound(wanted: Any) -> bool:
    """">= x" / "<= x": a bound on a number, not a value to equal."""
    return isinstance(wanted, str) and wanted.startswith(_BOUNDS)


def _meets(value: Any, wanted: Any) -> bool:
    if _is_bound(wanted):
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        bound = float(wanted[2:])
        return value >= bound if wanted.startswith(">=") else value <= bound
    return value == wanted


def _check_when(path: Path, i: int, method: str, when: Any) -> dict[str, Any]:
    if not isinstance(when, dict) or not when:
        raise UserError(f"{path}: entry {i} ({method}): when is {when!r}; give a mapping of config keys to values, e.g. {{primitive_reward: smdp}}")
    for key, wanted in when.items():
        if _is_bound(wanted):
            try:
                float(wanted[2:])
            except ValueError:
                raise UserError(f"{path}: entry {i} ({method}): when.{key} is {wanted!r}; a bound is '>= <number>' or '<= <number>'") from None
    return dict(when)


def load_learning_verdicts(path: Path | None) -> list[LearningVerdict]:
    """The verdicts of `path` (None: the default file, or none when it does not exist)."""
    if path is None:
        if not DEFAULT_FILE.exists():
            return []
        path = DEFAULT_FILE
    if not path.exists():
        raise UserError(f"--learning-verdicts: {path} not found")
    try:
        raw = yaml.safe_load(path.read_text()) or []
    except yaml.YAMLError as exc:
        raise UserError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(raw, list):
        raise UserError(f"{path}: give a list of entries (method, shown_to_learn, why, see)")
    verdicts = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, dict) or set(entry) - {"when"} != _KEYS:
            got = sorted(entry) if isinstance(entry, dict) else type(entry).__name__
            raise UserError(f"{path}: entry {i} has {got}; give exactly {sorted(_KEYS)} (and optionally when)")
        if not isinstance(entry["shown_to_learn"], bool):
            raise UserError(f"{path}: entry {i} ({entry['method']}): shown_to_learn is {entry['shown_to_learn']!r}; give true or false")
        when = _check_when(path, i, entry["method"], entry["when"]) if "when" in entry else {}
        verdicts.append(LearningVerdict(str(entry["method"]), entry["shown_to_learn"], str(entry["why"]).strip(), str(entry["see"]), when))
    keys = [_key(v) for v in verdicts]
    if len(set(keys)) != len(keys):
        twice = sorted({k[0] for k in keys if keys.count(k) > 1})
        raise UserError(f"{path}: a method is listed twice with the same when ({', '.join(twice)})")
    return verdicts


def _key(verdict: LearningVerdict) -> tuple[str, str]:
    return verdict.method, json.dumps(verdict.when, sort_keys=True)


@dataclass
class _Marks:
    by_method: dict[str, list[LearningVerdict]]
    configs: dict[str, list[dict[str, Any]]]  # report row name (method[key=value,...]) -> its runs' resolved configs
    named: dict[tuple[str, str], LearningVerdict]  # the not-shown verdicts the report has labelled a row with so far


_MARKS: contextvars.ContextVar[_Marks | None] = contextvars.ContextVar("learning_marks", default=None)


@contextmanager
def marking(verdicts: list[LearningVerdict], configs: dict[str, list[dict[str, Any]]] | None = None) -> Iterator[None]:
    """While the report renders: rows whose verdict is not shown to learn carry MARK in their
    labels. `configs`: each row name's runs' resolved configs (what a verdict's `when` is met by)."""
    by_method: dict[str, list[LearningVerdict]] = {}
    for verdict in verdicts:
        by_method.setdefault(verdict.method, []).append(verdict)
    token = _MARKS.set(_Marks(by_method, configs or {}, {}))
    try:
        yield
    finally:
        _MARKS.reset(token)


def verdict_for(method: str, row: str, marks: _Marks) -> LearningVerdict | None:
    """The verdict that speaks for a report row of `method` (row: its name, method[key=value,...])."""
    entries = marks.by_method.get(method, [])
    configs = marks.configs.get(row, [])
    met = [v for v in entries if v.when and configs and all(v.judges(c) for c in configs)]
    if met:
        return max(met, key=lambda v: len(v.when))
    return next((v for v in entries if not v.when), None)


def mark_of(method: str, row: str | None = None) -> str:
    """MARK for a row of a method not shown to learn (noting that the report named it), else ""."""
    marks = _MARKS.get()
    if marks is None:
        return ""
    verdict = verdict_for(method, row or method, marks)
    if verdict is None or verdict.shown_to_learn:
        return ""
    marks.named[_key(verdict)] = verdict
    return MARK


def named_unproven() -> list[LearningVerdict]:
    """The not-shown verdicts the report has labelled a row with, in name order."""
    marks = _MARKS.get()
    return [] if marks is None else [marks.named[k] for k in sorted(marks.named)]


def when_text(verdict: LearningVerdict) -> str:
    """`primitive_reward=last, ...`: the configurations a verdict speaks for ("" for every one)."""
    return ", ".join(f"{key} {value}" if _is_bound(value) else f"{key}={value}" for key, value in sorted(verdict.when.items()))
