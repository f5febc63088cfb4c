"""`harness bench sampler`: what the E²DT refresh costs, stage by stage, and what share of an e2dt
run's wall time it takes.

Part 1 (micro): on the task's shared offline logs at the chosen budget's e2dt config, time
`repeats` full refreshes of the E²DT sampler: pool gathering, the embedding pass z(w), the M
MC-dropout passes, the rest of q(w), the median bandwidth + greedy k-DPP, and, for scale, one
gradient update and the K updates between two refreshes.

Part 2 (share): a real e2dt run (`run_one`, into a temporary results folder unless `results` is
given) and the sum of its selection.csv refresh times against the run's wall time. The target is
a share <= 15% at the quick budget with the default K.

Arguments (`--set key=value`): task (nut_assembly), budget (quick), seed (0), repeats (3),
run (true), results (a temp folder), data_dir (the default data dir), device (auto; also
`harness bench sampler --device cuda`), threads (the
harness default), overrides (a list of "key=value" strings for the e2dt config).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

from harness.registry import register_benchmark

TARGET_SHARE = 0.15


def _table(title: str, header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    line = lambda cells: "| " + " | ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))) + " |"  # noqa: E731
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([title, line(header), sep, *(line(r) for r in rows)])


def _micro(task_name: str, budget_name: str, seed: int, repeats: int, data_dir: Path, device: str, overrides: tuple) -> tuple[str, dict[str, float]]:
    from harness.logs.cache import LogsSpec, load_or_make_logs
    from harness.method_config import resolve_config
    from harness.protocol.budget import get_budget
    from harness.registry import get_task
    from methods.dt.learner import DTLearner, shape_from_config
    from methods.dt.sampling.e2dt_sampler import E2DTSampler
    from methods.dt.training import initial_buffer
    from methods.obs_normalizer import ObsNormalizer

    task = get_task(task_name)
    budget = get_budget(budget_name, task)
    task.check_available()
    cfg = resolve_config("e2dt", task_name, budget_name, overrides)
    E2DTSampler.check_config(cfg)
    dataset = load_or_make_logs(task, LogsSpec.from_budget(task, budget), data_dir)
    horizon = budget.horizon_for(task.name, task.default_horizon)
    torch.manual_seed(seed)
    learner = DTLearner(shape_from_config(cfg, dataset.obs_dim, dataset.act_dim, horizon), cfg, ObsNormalizer.from_dataset(dataset), device)
    buffer = initial_buffer(dataset, int(cfg["buffer_capacity"]), int(cfg["H"]))
    rows: list[dict[str, Any]] = []
    sampler = E2DTSampler(cfg, seed, len(task.stage_names), lambda **row: rows.append(row))
    for r in range(repeats + 1):  # the first refresh warms up
        sampler.refresh(buffer, learner, r)
    rows = rows[1:]
    batch = sampler.sample(buffer, learner, int(cfg["batch_size"]), 1)
    windows = buffer.windows(batch.ids)
    learner.update(learner.inputs(windows), batch.weights)
    t = time.perf_counter()
    for _ in range(5):
        learner.update(learner.inputs(buffer.windows(batch.ids)), batch.weights)
    update_s = (time.perf_counter() - t) / 5
    stages = [
        ("pool + windows", None),
        ("embed z(w)", "embed_s"),
        (f"MC-dropout (M={cfg['mc_passes']})", "uncertainty_s"),
        ("rest of q(w)", "quality_s"),
        ("sigma + k-DPP", "dpp_s"),
        ("whole refresh", "refresh_s"),
    ]
    med = {key: statistics.fmean(float(r[key]) for r in rows) for _, key in stages if key}
    med["pool"] = med["refresh_s"] - med["embed_s"] - med["uncertainty_s"] - med["quality_s"] - med["dpp_s"]
    k_updates = int(cfg["K"]) * update_s
    out = []
    for label, key in stages:
        value = med["pool"] if key is None else med[key]
        out.append([label, f"{value:.4f}", f"{100 * value / med['refresh_s']:.1f}%", f"{100 * value / (k_updates + med['refresh_s']):.2f}%"])
    out.append([f"one DT update (B={int(cfg['batch_size'])})", f"{update_s:.4f}", "", ""])
    out.append([f"K={cfg['K']} updates", f"{k_updates:.3f}", "", ""])
    title = (
        f"E²DT refresh at {budget_name} on {task_name}: N={rows[0]['N']} k={rows[0]['k']} H={cfg['H']} d={cfg['embed_dim']} "
        f"layers={cfg['n_layers']} |D|={buffer.n_windows} windows, mean of {repeats} refreshes, torch threads={torch.get_num_threads()}, device={device}"
    )
    table = _table(title, ["stage", "seconds", "of refresh", "of (K updates + refresh)"], out)
    return table, {"refresh_s": med["refresh_s"], "update_s": update_s, "K": float(cfg["K"])}


def _share(task_name: str, budget_name: str, seed: int, results: Path, data_dir: Path, device: str, overrides: tuple) -> str:
    import pandas as pd

    from harness.protocol.spec import RunSpec
    from harness.runner import run_one

    started = time.perf_counter()
    outcome = run_one(RunSpec("e2dt", task_name, seed, budget_name, overrides), results, data_dir, device=device, command="harness bench sampler", show_progress=False)
    elapsed = time.perf_counter() - started
    summary = outcome.summary or {}
    wall = float(summary.get("wall_s", elapsed))
    sel = pd.read_csv(outcome.folder / "selection.csv")
    train = pd.read_csv(outcome.folder / "train.csv")
    evals = pd.read_csv(outcome.folder / "eval.csv")
    eval_s = float(evals["eval_wall_s"].sum())
    rows = []
    for label, col in (("embed z(w)", "embed_s"), ("MC-dropout", "uncertainty_s"), ("rest of q(w)", "quality_s"), ("sigma + k-DPP", "dpp_s"), ("whole refreshes", "refresh_s")):
        total = float(sel[col].sum())
        rows.append([label, f"{total:.2f}", f"{100 * total / wall:.2f}%", f"{100 * total / max(wall - eval_s, 1e-9):.2f}%"])
    rows.append(["evaluations (protocol)", f"{eval_s:.2f}", f"{100 * eval_s / wall:.2f}%", ""])
    rows.append(["run wall time", f"{wall:.2f}", "100%", ""])
    share = float(sel["refresh_s"].sum()) / wall
    verdict = "meets" if share <= TARGET_SHARE else "MISSES"
    title = (
        f"share of an e2dt run ({outcome.state}: {budget_name}/{task_name}/seed{seed}, {len(sel)} refreshes, "
        f"{int(train['updates'].iloc[-1])} updates, final success_once={summary.get('final_success_once', float('nan')):.2f})"
    )
    table = _table(title, ["stage", "seconds", "of run wall", "of run wall minus evals"], rows)
    return table + f"\nrefresh share {100 * share:.2f}% of the run's wall time: {verdict} the <= {100 * TARGET_SHARE:.0f}% target (records: {outcome.folder})"


@register_benchmark("sampler")
def run(
    console_print=print,
    task: str = "nut_assembly",
    budget: str = "quick",
    seed: int = 0,
    repeats: int = 3,
    run: bool = True,  # noqa: A002 - the benchmark's own argument name
    results: str | None = None,
    data_dir: str | None = None,
    device: str = "auto",
    threads: int | None = None,
    overrides: list[str] | None = None,
) -> dict[str, Any]:
    """Print the refresh-cost table (and, with run=true, the share-of-run table); return the numbers."""
    from harness.logs.cache import default_data_dir
    from harness.method_config import parse_overrides
    from harness.runner import resolve_device

    device = resolve_device(device)
    parsed = parse_overrides("e2dt", list(overrides or []))
    n_threads = int(threads or os.environ.get("HARNESS_TORCH_THREADS", "1"))
    torch.set_num_threads(n_threads)
    data = Path(data_dir) if data_dir else default_data_dir()
    table, numbers = _micro(task, budget, seed, int(repeats), data, device, parsed)
    console_print(table)
    if run:
        os.environ.setdefault("HARNESS_TORCH_THREADS", str(n_threads))
        if results:
            console_print(_share(task, budget, seed, Path(results), data, device, parsed))
        else:
            with tempfile.TemporaryDirectory(prefix="bench-sampler-") as tmp:
                console_print(_share(task, budget, seed, Path(tmp), data, device, parsed))
    return numbers
