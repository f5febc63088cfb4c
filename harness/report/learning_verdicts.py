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
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import yaml

from harness.errors import UserError

DEFAULT_FILE = Path(__file__).resolve().parents[2] / "reports" / "credibility" / "verdicts.yaml"
MARK = "†"
_KEYS = {"method", "shown_to_learn", "why", "see"}


@dataclass(frozen=True)
class LearningVerdict:
    method: str
    shown_to_learn: bool
    why: str
    see: str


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
        if not isinstance(entry, dict) or set(entry) != _KEYS:
            got = sorted(entry) if isinstance(entry, dict) else type(entry).__name__
            raise UserError(f"{path}: entry {i} has {got}; give exactly {sorted(_KEYS)}")
        if not isinstance(entry["shown_to_learn"], bool):
            raise UserError(f"{path}: entry {i} ({entry['method']}): shown_to_learn is {entry['shown_to_learn']!r}; give true or false")
        verdicts.append(LearningVerdict(str(entry["method"]), entry["shown_to_learn"], str(entry["why"]).strip(), str(entry["see"])))
    methods = [v.method for v in verdicts]
    if len(set(methods)) != len(methods):
        raise UserError(f"{path}: a method is listed twice ({', '.join(sorted({m for m in methods if methods.count(m) > 1}))})")
    return verdicts


@dataclass
class _Marks:
    not_shown: dict[str, LearningVerdict]
    named: set[str]  # the marked methods the report has labelled so far


_MARKS: contextvars.ContextVar[_Marks | None] = contextvars.ContextVar("learning_marks", default=None)


@contextmanager
def marking(verdicts: list[LearningVerdict]) -> Iterator[None]:
    """While the report renders: methods not shown to learn carry MARK in their labels."""
    token = _MARKS.set(_Marks({v.method: v for v in verdicts if not v.shown_to_learn}, set()))
    try:
        yield
    finally:
        _MARKS.reset(token)


def mark_of(method: str) -> str:
    """MARK for a method not shown to learn (noting that the report named it), else ""."""
    marks = _MARKS.get()
    if marks is None or method not in marks.not_shown:
        return ""
    marks.named.add(method)
    return MARK


def named_unproven() -> list[LearningVerdict]:
    """The marked methods the report has named, in name order."""
    marks = _MARKS.get()
    return [] if marks is None else [marks.not_shown[m] for m in sorted(marks.named)]
