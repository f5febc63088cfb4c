"""Run the `harness` CLI in a subprocess, as a user would."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def harness(*args: str, timeout: float = 300, env: dict | None = None, cwd: Path | None = None, script: str | None = None) -> subprocess.CompletedProcess:
    """`harness ARGS` as `python -m harness.cli ARGS`, or through `script` (python -c) that ends by calling the CLI."""
    full_env = os.environ | {"HARNESS_QUIET": "1", "PYTHONPATH": str(ROOT)} | (env or {})
    return subprocess.run(
        [sys.executable, *(["-c", script] if script else ["-m", "harness.cli"]), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=full_env,
        cwd=cwd or ROOT,
        stdin=subprocess.DEVNULL,
    )


def harness_in_process(capsys, *args: str) -> subprocess.CompletedProcess:
    """`harness ARGS` through the console script's `main` in this process: its exit code, stdout
    and stderr, as a subprocess would give them, without its seconds of imports. For commands that
    run nothing heavy (usage errors, refusals, --dry-run); runs go through `harness`."""
    from harness.cli import main

    try:
        main(list(args))
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, captured.out, captured.err)
