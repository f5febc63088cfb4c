"""`harness bench dpp`: speed, agreement and memory of the greedy k-DPP MAP selection.

For each pool size N (k = round(k_over_n·N), embeddings z ~ N(0, I_d) in float32, quality
q ~ U[0, 1], σ = median pairwise distance, λ = 1e-3) it times `greedy_kdpp_map` (float32,
best of `repeats`) and the float64 NumPy reference `greedy_kdpp_map_naive` (once), checks
that both select the same set, and reports memory two ways:

* peak MiB: *measured* peak resident-set growth of one fast selection in a fresh subprocess
  (the RSS high-water mark VmHWM is reset through /proc/self/clear_refs first, and compared
  with VmRSS before the call; falls back to ru_maxrss growth), so torch's allocations count;
* buffers MiB: the analytic size of the buffers the fast path allocates.

The naive reference costs O(k² N); above `naive_max_n` it is skipped (its time is estimated
from the largest measured size by N·k² scaling and said so in the row) and the selected set
is compared against the fast path run in float64 instead.
"""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from harness.registry import register_benchmark
from methods.selection.joint_kernel import median_bandwidth
from methods.selection.kdpp_greedy import greedy_kdpp_map, greedy_kdpp_map_naive

__all__ = ["bench_dpp", "bench_inputs", "fast_path_buffer_bytes", "measure_peak_rss_mib", "run"]

_REPO_ROOT = Path(__file__).resolve().parents[1]

_MEMORY_PROBE = """
import json, resource, sys
import numpy as np, torch
sys.path.insert(0, {root!r})
from benchmarks.dpp import bench_inputs
from methods.selection.kdpp_greedy import greedy_kdpp_map

def status_kib(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise KeyError(field)

torch.set_num_threads({threads})
z, q = bench_inputs({n}, {d}, {seed})
greedy_kdpp_map(z[:256], q[:256], 16, {sigma!r}, {lam!r})  # warm-up: threads, kernels
try:  # reset the RSS high-water mark so that import-time peaks do not hide the selection's
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    before, how = status_kib("VmRSS"), "VmHWM after clear_refs - VmRSS before"
except OSError:
    before, how = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "ru_maxrss growth"
greedy_kdpp_map(z, q, {k}, {sigma!r}, {lam!r})
after = status_kib("VmHWM") if how.startswith("VmHWM") else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({{"kib": after - before, "how": how}}))
"""


def bench_inputs(n: int, d: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random benchmark inputs: z ~ N(0, I_d) float32 [n, d], q ~ U[0, 1] float64 [n] (seeded by (seed, n))."""
    rng = np.random.default_rng([seed, n])
    return rng.standard_normal((n, d), dtype=np.float32), rng.uniform(0.0, 1.0, n)


def fast_path_buffer_bytes(n: int, k: int, d: int, flush_every: int = 64, itemsize: int = 4) -> int:
    """Bytes `greedy_kdpp_map` allocates at its peak (analytic, float32): the N×k coordinates,
    k×k Uᵀ, two N×(d+2) augmented feature copies, k×(d+2) chosen features, three N×flush_every
    flush temporaries, O(N) vectors, plus the centred N×d copy of z alive while the features are
    built (it is freed before the selection loop, so this is an upper bound)."""
    elements = n * k + k * k + 2 * n * (d + 2) + k * (d + 2) + 3 * n * flush_every + flush_every**2 + 8 * n + n * d
    return elements * itemsize


def measure_peak_rss_mib(n: int, k: int, d: int, seed: int, sigma: float, lam: float, timeout_s: float = 600.0) -> float | None:
    """Measured peak-RSS growth (MiB) of one fast selection in a fresh subprocess (same torch
    thread count as this process); None if it failed."""
    code = _MEMORY_PROBE.format(root=str(_REPO_ROOT), n=n, d=d, seed=seed, k=k, sigma=float(sigma), lam=float(lam), threads=torch.get_num_threads())
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout_s, check=True, cwd=_REPO_ROOT)
        return json.loads(out.stdout.strip().splitlines()[-1])["kib"] / 1024.0
    except (subprocess.SubprocessError, OSError, ValueError, KeyError, IndexError):
        return None


def bench_dpp(
    sizes: tuple[int, ...] | list[int] = (1000, 5000, 10000, 20000),
    k_over_n: float = 0.1,
    d: int = 128,
    seed: int = 0,
    repeats: int = 3,
    include_naive: bool = True,
    *,
    lam: float = 1e-3,
    naive_max_n: int = 10000,
    measure_memory: bool = True,
    threads: int | None = None,
) -> list[dict[str, Any]]:
    """Time fast vs naive greedy k-DPP MAP on random inputs; one dict per N (see module docstring).

    `threads` sets torch's thread count for the run (restored afterwards); None keeps the
    environment's. The naive path runs on NumPy's BLAS threads either way.

    Row keys: n, k, d, fast_s (best of repeats), fast_runs_s, naive_s (None if skipped),
    naive_note, speedup, same_set, same_order, reference, log_det_fast, log_det_reference,
    peak_rss_mib (measured, None if not measured), buffers_mib (analytic), threads.
    """
    if not 0.0 < k_over_n <= 1.0:
        raise ValueError(f"k_over_n must be in (0, 1], got {k_over_n!r}")
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    if threads is not None and threads < 1:
        raise ValueError(f"threads must be >= 1, got {threads!r}")
    previous_threads = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(int(threads))
    try:
        return _bench_rows(sizes, k_over_n, d, seed, repeats, include_naive, lam, naive_max_n, measure_memory)
    finally:
        torch.set_num_threads(previous_threads)


def _bench_rows(sizes: tuple[int, ...] | list[int], k_over_n: float, d: int, seed: int, repeats: int, include_naive: bool, lam: float, naive_max_n: int, measure_memory: bool) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    naive_rate: float | None = None  # seconds per N·k² of the largest naive run so far
    z0, q0 = bench_inputs(256, d, seed)
    greedy_kdpp_map(z0, q0, 16, median_bandwidth(z0), lam)  # warm-up: threads, kernels
    for n in sizes:
        n = int(n)
        k = max(1, int(round(k_over_n * n)))
        z, q = bench_inputs(n, d, seed)
        sigma = median_bandwidth(z, rng=seed)
        fast_runs = []
        fast = None
        for _ in range(repeats):
            started = time.perf_counter()
            fast = greedy_kdpp_map(z, q, k, sigma, lam)
            fast_runs.append(time.perf_counter() - started)
        assert fast is not None
        fast_s = min(fast_runs)
        naive_s: float | None = None
        if include_naive and n <= naive_max_n:
            started = time.perf_counter()
            reference = greedy_kdpp_map_naive(z, q, k, sigma, lam)
            naive_s = time.perf_counter() - started
            naive_rate = naive_s / (n * k * k)
            ref_name, note = "naive float64", ""
        else:
            reference = greedy_kdpp_map(z, q, k, sigma, lam, dtype=torch.float64)
            ref_name = "fast float64"
            if not include_naive:
                note = "naive not run (include_naive=False)"
            else:
                estimate = f", est. {naive_rate * n * k * k:.1f} s by N·k² scaling" if naive_rate else ""
                note = f"naive skipped: N > naive_max_n={naive_max_n}{estimate}"
        peak = measure_peak_rss_mib(n, k, d, seed, sigma, lam) if measure_memory else None
        rows.append(
            {
                "n": n,
                "k": k,
                "d": d,
                "fast_s": fast_s,
                "fast_runs_s": fast_runs,
                "naive_s": naive_s,
                "naive_note": note,
                "speedup": (naive_s / fast_s) if naive_s is not None and fast_s > 0 else None,
                "same_set": bool(set(fast.indices.tolist()) == set(reference.indices.tolist())),
                "same_order": bool(np.array_equal(fast.indices, reference.indices)),
                "reference": ref_name,
                "log_det_fast": fast.log_det,
                "log_det_reference": reference.log_det,
                "peak_rss_mib": peak,
                "buffers_mib": fast_path_buffer_bytes(n, k, d) / 2**20,
                "threads": torch.get_num_threads(),
            }
        )
    return rows


def _fmt(x: float | None, spec: str) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _table_lines(rows: list[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    header = ["N", "k", "fast s", "naive s", "speed-up", "same set", "Δ log det", "peak MiB", "buffers MiB"]
    body = []
    for r in rows:
        same = ("yes" if r["same_set"] else "NO") + ("" if r["reference"] == "naive float64" else " (vs fast f64)")
        body.append(
            [
                str(r["n"]),
                str(r["k"]),
                _fmt(r["fast_s"], ".3f"),
                _fmt(r["naive_s"], ".3f"),
                _fmt(r["speedup"], ".1f") + ("×" if r["speedup"] else ""),
                same,
                _fmt((r["log_det_fast"] - r["log_det_reference"]) / max(abs(r["log_det_reference"]), 1e-300), ".1e"),
                _fmt(r["peak_rss_mib"], ".1f"),
                _fmt(r["buffers_mib"], ".1f"),
            ]
        )
    return header, body


def _render(rows: list[dict[str, Any]], console_print: Callable[..., Any]) -> None:
    header, body = _table_lines(rows)
    threads = rows[0]["threads"] if rows else torch.get_num_threads()
    title = f"greedy k-DPP MAP (d={rows[0]['d'] if rows else '-'}, float32 fast vs float64 naive, {threads} torch threads)"
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:
        Console = Table = None  # type: ignore[assignment,misc]
    if Table is not None:
        table = Table(title=title)
        for name in header:
            table.add_column(name, justify="left" if name == "same set" else "right")
        for line in body:
            table.add_row(*line)
        if isinstance(getattr(console_print, "__self__", None), Console):
            console_print(table)
        else:
            buffer = io.StringIO()
            Console(file=buffer, width=120, no_color=True, force_terminal=False).print(table)
            console_print(buffer.getvalue().rstrip("\n"))
    else:
        widths = [max(len(h), *(len(line[i]) for line in body)) for i, h in enumerate(header)]
        console_print(title)
        console_print("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
        for line in body:
            console_print("  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)))
    for r in rows:
        if r["naive_note"]:
            console_print(f"N={r['n']}: {r['naive_note']}")
    console_print("Δ log det: (log det L_Y fast − reference) / |reference|; float32 may swap near-tied picks.")
    console_print("peak MiB: measured peak-RSS growth of one fast selection in a fresh subprocess (VmHWM reset via clear_refs); buffers MiB: analytic size of the fast path's buffers.")


@register_benchmark("dpp")
def run(console_print: Callable[..., Any] = print, **kwargs: Any) -> list[dict[str, Any]]:
    """`harness bench dpp [--set sizes=[1000,5000] --set repeats=3 ...]`: print and return `bench_dpp` rows."""
    if "sizes" in kwargs and isinstance(kwargs["sizes"], int):
        kwargs["sizes"] = (kwargs["sizes"],)
    rows = bench_dpp(**kwargs)
    _render(rows, console_print)
    return rows
