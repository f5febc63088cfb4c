"""The device a run was recorded on, per segment (the first start and every resume).

status.json's `segments` list has one entry per process that ran the run: when it started,
the host and its boot id, the device (`cpu` / `cuda`, and the GPU's name), the CPU's model and the instruction
set torch dispatches its CPU kernels to (`cpu_capability`: AVX512, AVX2, ...), determinism,
torch threads and the simulator backends. A resume whose device or sim backend differs from the last segment's would
mix two devices' numerics in one run's records (a Slurm requeue on a CPU node, `--device auto`
rerun where no GPU is free): it is refused with one line (exit 2) unless
`--allow-device-change`, and then the change is written to log.txt and kept in `segments`.
A change of determinism, torch threads or CPU instruction set only warns in log.txt (same
device, possibly different floating-point results: two CPUs whose torch kernels differ give
losses that differ in the last digits, which a long training run amplifies; README,
"What is guaranteed per device").

Runs recorded before segments existed count config.json's `device` as their one segment.
"""

from __future__ import annotations

import platform
import socket
from datetime import UTC, datetime
from typing import Any

import torch

from harness.errors import UserError
from harness.records.store import RunFolder

REFUSED_KEYS = ("device", "sim_backend")  # a change here is refused without --allow-device-change
WARNED_KEYS = ("deterministic", "torch_threads", "cpu_capability", "render_backend")


def new_segment(device: str, deterministic: bool, torch_threads: int, sim_backend: str, render_backend: str) -> dict[str, Any]:
    """This process's segment (what it runs on now)."""
    segment: dict[str, Any] = {
        "at": datetime.now(UTC).isoformat(timespec="seconds"),
        "host": socket.gethostname(),
        "boot": boot_id(),
        "device": device,
        "cpu": cpu_model(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "deterministic": bool(deterministic),
        "torch_threads": int(torch_threads),
        "sim_backend": sim_backend,
        "render_backend": render_backend,
    }
    if device == "cuda":
        segment["gpu"] = torch.cuda.get_device_name()
    return segment


def boot_id() -> str:
    """This boot's id (Linux /proc/sys/kernel/random/boot_id; "" elsewhere): runs with one boot id
    ran on one machine as it was booted then (`harness plan` fits a speed per machine)."""
    try:
        with open("/proc/sys/kernel/random/boot_id", encoding="utf-8") as handle:
            return handle.read().strip()
    except OSError:
        return ""


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux, else what the platform reports)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def recorded_segments(folder: RunFolder) -> list[dict[str, Any]]:
    segments = folder.status().get("segments")
    if isinstance(segments, list) and segments:
        return [s for s in segments if isinstance(s, dict)]
    config = folder.read_json(folder.config_file) or {}
    return [{"device": config["device"]}] if config.get("device") else []


def _describe(segment: dict[str, Any]) -> str:
    return f"{segment.get('device', '?')} (sim backend {segment.get('sim_backend', 'cpu')})"


def check_resume(run_id: str, previous: list[dict[str, Any]], segment: dict[str, Any], allow: bool) -> list[str]:
    """UserError when the resume changes device or sim backend and `allow` is False; else the
    log lines naming what changed (empty when nothing did)."""
    if not previous:
        return []
    last = previous[-1]
    changed = [k for k in REFUSED_KEYS if k in last and last[k] != segment[k]]
    if changed and not allow:
        raise UserError(
            f"run {run_id} was recorded on {_describe(last)} and would resume on {_describe(segment)}: one run's records would mix two devices; "
            f"resume it with --device {last.get('device')}" + (f" --sim-backend {last['sim_backend']}" if "sim_backend" in changed else "") + ", or pass --allow-device-change"
        )
    notes = [f"device change allowed (--allow-device-change): {k} {last[k]!r} -> {segment[k]!r}" for k in changed]
    notes += [f"warning: {k} was {last[k]!r}, now {segment[k]!r}: records may differ from an uninterrupted run's" for k in WARNED_KEYS if k in last and last[k] != segment[k]]
    return notes
