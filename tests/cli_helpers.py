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
