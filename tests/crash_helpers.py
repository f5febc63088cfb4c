"""Simulated kills for the resume tests: a run dies right after its n-th evaluation has
written its row, before the checkpoint that would follow it."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import pytest


class SimulatedKill(RuntimeError):
    pass


@contextmanager
def killed_after_evaluation(monkeypatch: pytest.MonkeyPatch, n: int) -> Iterator[None]:
    """The run started inside the block must die with SimulatedKill at its n-th evaluation
    (the block fails if it does not); evaluations behave normally again after the block."""
    from harness import method_api

    original = method_api.TrainContext.evaluate_if_due
    calls = {"n": 0}

    def crashing(self, policy):
        row = original(self, policy)
        if row is not None:
            calls["n"] += 1
            if calls["n"] == n:
                raise SimulatedKill("simulated kill")
        return row

    monkeypatch.setattr(method_api.TrainContext, "evaluate_if_due", crashing)
    try:
        with pytest.raises(SimulatedKill):
            yield
    finally:
        monkeypatch.setattr(method_api.TrainContext, "evaluate_if_due", original)
