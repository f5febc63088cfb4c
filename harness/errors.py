"""The one exception type for failures a user can cause (exit code 2, one line)."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable
from typing import TypeVar

T = TypeVar("T")


class UserError(Exception):
    """A failure caused by user input: printed as one line, exit code 2, nothing half-written."""

    exit_code = 2


def close_matches(value: object, choices: Iterable[object]) -> list[str]:
    """The choices a typo most likely meant: those `value` begins (`nut` -> `nut_assembly`),
    else the closest spellings (`rnu` -> `run`)."""
    text, names = str(value), sorted({str(c) for c in choices})
    starting = [n for n in names if text and n.startswith(text) and n != text]
    starting = starting or [n for n in names if text and n.lower().startswith(text.lower()) and n != text]
    return starting[:3] or difflib.get_close_matches(text, names, n=1, cutoff=0.6)


def did_you_mean(value: object, choices: Iterable[object]) -> str:
    """`: did you mean 'nut_assembly'?`, or "" when nothing is close."""
    matches = close_matches(value, choices)
    return f": did you mean {' or '.join(repr(m) for m in matches)}?" if matches else ""


def unknown_choice(kind: str, value: object, choices: Iterable[object]) -> UserError:
    """`unknown method 'foo' (valid: bc, dt, e2dt)` style error, with a suggestion when one is close."""
    choices = list(choices)
    valid = ", ".join(str(c) for c in sorted(choices, key=str)) or "none registered"
    return UserError(f"unknown {kind} {value!r} (valid: {valid}){did_you_mean(value, choices)}")


class UserErrors:
    """Collects the UserErrors of several checks, so one line reports every bad name at once."""

    def __init__(self) -> None:
        self.messages: list[str] = []

    def check(self, function: Callable[..., T], *args: object, **kwargs: object) -> T | None:
        try:
            return function(*args, **kwargs)
        except UserError as exc:
            self.messages.append(str(exc))
            return None

    def raise_any(self) -> None:
        if self.messages:
            raise UserError("; ".join(dict.fromkeys(self.messages)))
