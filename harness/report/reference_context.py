"""The last lines of `harness run`: each finished run's final success beside the committed
reference benchmark's number for the same method and task (reports/reference/results.csv,
rendered from reports/reference/records/) and the paper's (reports/paper_values.yaml).

The reference is looked up in the checkout the harness runs from; an installed copy without the
reports/ folder prints the run's own number only.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from harness.report.paper_values import load_paper_values

REPO_ROOT = Path(__file__).resolve().parents[2]
REFERENCE_RESULTS = REPO_ROOT / "reports" / "reference" / "results.csv"
PAPER_VALUES = REPO_ROOT / "reports" / "paper_values.yaml"
SUCCESS_ITEMS = ("table1_robosuite", "table2_real_robot", "table2_real_robot_arm", "maniskill_success", "other_tasks")
SIM_TWIN_TASKS = ("high_shelf", "stacking", "target_grasp")  # Table II's tasks simulated (the paper ran them on the arm)


def reference_success(method: str, task: str, path: Path = REFERENCE_RESULTS) -> tuple[float, float, int] | None:
    """(mean success %, CI half-width, seeds) of the reference benchmark's cell, or None."""
    if not path.is_file():
        return None
    with path.open(newline="") as handle:
        for row in csv.DictReader(handle):
            if row["item"] in SUCCESS_ITEMS and row["task"] == task and row["method"] == method and row["metric"] == "success_pct" and row["value"] != "":
                low, high = float(row["ci_low"] or "nan"), float(row["ci_high"] or "nan")
                half = (high - low) / 2 if not (math.isnan(low) or math.isnan(high)) else float("nan")
                return float(row["value"]), half, int(float(row["n_seeds"] or 0))
    return None


def reference_budget(path: Path = REFERENCE_RESULTS) -> str | None:
    """The reference benchmark's budget profile, read from its index page."""
    index = path.parent / "index.md"
    if not index.is_file():
        return None
    for line in index.read_text().splitlines():
        if line.startswith("- **budget**: `"):
            return line.split("`")[1]
    return None


def paper_success(method: str, task: str, path: Path = PAPER_VALUES) -> tuple[float, float | None] | None:
    if not path.is_file():
        return None
    for v in load_paper_values(path):
        if v.method == method and v.task == task and v.metric == "success_pct":
            return v.mean, v.ci
    return None


def context_lines(outcomes: list) -> list[str]:
    """One context line per (budget, task, method) of the finished jobs (seeds averaged)."""
    groups: dict[tuple[str, str, str], list[float]] = {}
    for o in outcomes:
        if o.final_success_once is None or o.run_id.count("/") != 4:
            continue
        budget, task, method, _variant, _seed = o.run_id.split("/")
        groups.setdefault((budget, task, method), []).append(float(o.final_success_once))
    lines = []
    for (budget, task, method), values in sorted(groups.items()):
        line = context_line(method, task, budget, sum(values) / len(values))
        lines.append(line if len(values) == 1 else line.replace(": final success_once", f": mean final success_once over {len(values)} runs", 1))
    return lines


def context_line(method: str, task: str, budget: str, final_success: float, results_csv: Path = REFERENCE_RESULTS, paper_yaml: Path = PAPER_VALUES) -> str:
    """One line: this run's final success_once, the reference benchmark's, the paper's."""
    parts = [f"{method} on {task} ({budget}): final success_once {final_success:.2f}"]
    ref = reference_success(method, task, results_csv)
    ref_budget = reference_budget(results_csv)
    if ref is not None:
        mean, half, n = ref
        ci = f" ± {half / 100:.2f}" if not math.isnan(half) else ""
        same = "same budget" if ref_budget == budget else f"budget {ref_budget}, not this run's {budget}"
        parts.append(f"reference benchmark {mean / 100:.2f}{ci} over {n} seeds ({same}; reports/reference/)")
    elif results_csv.is_file():
        parts.append("no reference benchmark cell for this method and task")
    else:
        parts.append("no reference benchmark in this installation (reports/reference/ is in the repository)")
    paper = paper_success(method, task, paper_yaml)
    if paper is not None:
        mean, ci = paper
        real_arm = " on the real myCobot 280; this run is its sim twin" if task in SIM_TWIN_TASKS else ""
        parts.append(f"paper {mean / 100:.2f}" + (f" ± {ci / 100:.2f}" if ci is not None else "") + f" (budget not stated by the paper{real_arm})")
    return "; ".join(parts)
