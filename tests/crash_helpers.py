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


# A real `kill -9` at a chosen moment of a run started through the CLI: this script runs
# `harness.cli.main()` (the entry point users call) after importing the test plugins and, when
# HARNESS_TEST_KILL is set, makes the process SIGKILL itself there:
#   "evaluation:N"  right after the N-th evaluation of the run has written its row (before the
#                   checkpoint that follows it), so the resume must cut the records back;
#   "checkpoint:S"  right after a checkpoint at online env step S has been written.
# No polling: the kill lands at the same point however loaded the machine is.
KILLABLE_CLI = """
import os, signal, sys
import tests.toy_task
from harness import method_api

where, _, at = os.environ.get("HARNESS_TEST_KILL", "").partition(":")
if where == "evaluation":
    evaluate_if_due, done = method_api.TrainContext.evaluate_if_due, []

    def evaluate_then_die(self, policy):
        row = evaluate_if_due(self, policy)
        done.extend([row] if row is not None else [])
        if len(done) == int(at):
            os.kill(os.getpid(), signal.SIGKILL)
        return row

    method_api.TrainContext.evaluate_if_due = evaluate_then_die
elif where == "checkpoint":
    save_checkpoint = method_api.TrainContext.save_checkpoint

    def save_then_die(self, state):
        save_checkpoint(self, state)
        if self.env_steps == int(at):
            os.kill(os.getpid(), signal.SIGKILL)

    method_api.TrainContext.save_checkpoint = save_then_die
from harness.cli import main

sys.argv = ["harness", *sys.argv[1:]]
main()
"""


def killable_harness(*args: str, kill: str = "", env: dict | None = None, cwd=None):
    """`harness ARGS` in a subprocess with the test plugins imported (the toy task, also in pool
    workers), SIGKILLed at `kill` (see KILLABLE_CLI; "" runs to the end)."""
    from tests.cli_helpers import harness

    return harness(*args, script=KILLABLE_CLI, env={"HARNESS_IMPORTS": "tests.toy_task", "HARNESS_TEST_KILL": kill} | (env or {}), cwd=cwd)


def signal_a_worker_mid_trial(study, procs, sig: int, results, timeout: float = 180):
    """Send `sig` to whichever sweep worker of `procs` is first seen inside one of its trial's
    runs, and return it. "Inside" is checked with the worker stopped (SIGSTOP): its trial is
    RUNNING and a run folder under `results` is `running` with its pid, so the signal lands in
    the run (training), not between two trials nor in the middle of a write to the study's
    storage; then it is continued (SIGCONT). Neither worker has to get work first."""
    import json
    import os
    import signal
    import time
    from pathlib import Path

    from optuna.trial import TrialState

    def inside_a_run(pid):
        if not any(t.state == TrialState.RUNNING and (t.user_attrs.get("worker") or {}).get("pid") == pid for t in study.get_trials(deepcopy=False)):
            return False
        for path in Path(results).rglob("status.json"):
            try:
                status = json.loads(path.read_text())
            except (OSError, ValueError):
                continue
            if status.get("state") == "running" and status.get("pid") == pid:
                return True
        return False

    deadline = time.monotonic() + timeout
    while True:
        for proc in procs:
            if proc.poll() is None and inside_a_run(proc.pid):
                os.kill(proc.pid, signal.SIGSTOP)
                inside = proc.poll() is None and inside_a_run(proc.pid)
                if inside:
                    os.kill(proc.pid, sig)
                os.kill(proc.pid, signal.SIGCONT)
                if inside:
                    return proc
        for proc in procs:
            assert proc.poll() in (None, 0), proc.communicate()
        assert time.monotonic() < deadline, "no worker was seen inside a trial's run"
        time.sleep(0.1)
