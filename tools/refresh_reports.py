"""Maintainer tool: after runs are added to a committed report's records, bring every derived file
up to date in one step.

    python tools/refresh_reports.py [--export RESULTS --only PREFIX --to reports/NAME/records]

1. (optional) `harness export` of finished runs from a results folder into a committed records folder;
2. reports/reference/README.md's v2 ledger ("What is done, what is left") from the records: each v2
   arm's finished seeds and the commit the runs were made at (their status.json `git_commit`);
3. every committed report re-rendered, with the options tests/test_report_headline.py renders them with;
4. reports/reference/README.md's backtest block: what `harness plan --backtest` prints on the records;
5. README.md's claims table: the committed reports' claims merged (tools/claims_overview.py).

The prose that quotes these numbers (README.md's v2 and claims sentences, the backtest's "agree within")
is left to the writer; tests/test_doc_numbers.py and tests/test_plan.py say which sentence went stale.
Not part of the harness: it edits this repository's docs, and imports the report tests' table of
committed reports so that the two cannot drift.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import subprocess
import sys
from datetime import date
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
REFERENCE_README = REPO / "reports/reference/README.md"
LEDGER_HEADER = "| task | dt |"
LEDGER_TASKS = ["nut_assembly", "block_stack", "pick_place", "door_open"]
ABLATION_TASKS = {"nut_assembly"}  # Table III's two ablations run on nut_assembly only
BACKTEST_ARGS = [
    "plan",
    "--method",
    "dt,e2dt,e2dt[is_exponent=0.5],e2dt-quality-only,e2dt-diversity-only,relo,her",
    "--task",
    "nut_assembly,block_stack,door_open,pick_place",
    "--budget",
    "medium",
    "--effect",
    "0.15",
    "--workers",
    "2",
    "--records",
    "reports/reference/records",
    "--backtest",
]
CLAIMS_HEADER = "| Claims of | claims | reproduces |"


def ledger_arms() -> tuple[dict[str, tuple[str, dict]], set[tuple[str, str]]]:
    """v2's ledger columns -> (method, overrides), and those arms as (method, overrides JSON)."""
    sys.path.insert(0, str(REPO / "tests"))
    from test_doc_numbers import LEDGER_ARMS, V2_ARMS  # the test that checks the ledger names its columns

    return LEDGER_ARMS, V2_ARMS


def refresh_ledger() -> None:
    arms, v2_arms = ledger_arms()
    finished: dict[tuple[str, str, str], set[int]] = {}
    commits: dict[str, set[str]] = {}
    for summary in (REPO / "reports/reference/records/medium").glob("*/*/*/seed*/summary.json"):
        spec = json.loads((summary.parent / "spec.json").read_text())
        overrides = json.dumps(spec["overrides"], sort_keys=True)
        if (spec["method"], overrides) not in v2_arms:
            continue  # issue 32's baselines: their own ledger, written by hand (tests/test_doc_numbers.py checks it)
        status = json.loads((summary.parent / "status.json").read_text())
        finished.setdefault((spec["task"], spec["method"], overrides), set()).add(spec["seed"])
        commits.setdefault(spec["task"], set()).add(status["git_commit"][:7])
    lines = REFERENCE_README.read_text(encoding="utf-8").splitlines()
    start = lines.index(next(line for line in lines if line.startswith(LEDGER_HEADER)))
    columns = [c.strip() for c in lines[start].strip("|").split("|")]
    old_rows = {}
    i = start + 2
    while i < len(lines) and lines[i].startswith("|"):
        cells = [c.strip() for c in lines[i].strip("|").split("|")]
        old_rows[cells[0]] = cells
        i += 1
    rows = []
    for task in LEDGER_TASKS:
        cells = [task]
        for arm in columns[1:-1]:
            method, overrides = arms[arm]
            seeds = sorted(finished.get((task, method, json.dumps(overrides, sort_keys=True)), ()))
            if seeds:
                cells.append(", ".join(map(str, seeds)))
            else:
                cells.append("—" if task in ABLATION_TASKS or method not in ("e2dt-quality-only", "e2dt-diversity-only") else "")
        made_at = commits.get(task)
        if made_at and len(made_at) > 1:
            raise SystemExit(f"{task}'s runs were made at several commits: {sorted(made_at)}")
        cells.append(next(iter(made_at)) if made_at else old_rows[task][-1])
        rows.append("|" + "|".join(f" {c} " if c else " " for c in cells) + "|")
    lines[start + 2 : i] = rows
    text = "\n".join(lines) + "\n"
    text = re.sub(r"Done, in records/ \(\d{4}-\d{2}-\d{2}\):", f"Done, in records/ ({date.today().isoformat()}):", text)
    REFERENCE_README.write_text(text, encoding="utf-8")


def rerender_all() -> None:
    sys.path.insert(0, str(REPO))
    sys.path.insert(0, str(REPO / "tests"))
    from test_report_headline import COMMITTED_REPORTS

    from harness.report.build import write_report
    from harness.report.model import ReportOptions

    for name, options in sorted(COMMITTED_REPORTS.items()):
        write_report(ReportOptions(results=Path(f"reports/{name}/records"), out=Path(f"reports/{name}"), learning_verdicts=REPO / "reports/credibility/verdicts.yaml", **options))
        print(f"re-rendered reports/{name}")


def refresh_backtest() -> None:
    from harness.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        main(BACKTEST_ARGS)
    printed = out.getvalue().splitlines()
    block = printed[printed.index(next(line for line in printed if line.startswith("backtest: "))) :]
    lines = REFERENCE_README.read_text(encoding="utf-8").splitlines()
    start = lines.index(next(line for line in lines if line.startswith("    backtest: ")))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("      total over "))
    lines[start : end + 1] = ["    " + line for line in block]
    REFERENCE_README.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(block[-1].strip())


def refresh_claims_table() -> None:
    from claims_overview import README_REPORTS, overview

    table = overview([REPO / r for r in README_REPORTS])
    readme = REPO / "README.md"
    lines = readme.read_text(encoding="utf-8").splitlines()
    start = lines.index(next(line for line in lines if line.startswith(CLAIMS_HEADER)))
    end = next(i for i in range(start, len(lines) + 1) if i == len(lines) or not lines[i].startswith("|"))
    lines[start:end] = table
    readme.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--export", type=Path, help="a results folder to export finished runs from")
    parser.add_argument("--only", help="the run prefix to export (medium/<task>/<method>/<variant>/)")
    parser.add_argument("--to", type=Path, default=REPO / "reports/reference/records")
    args = parser.parse_args()
    if args.export:
        command = ["harness", "export", "--results", str(args.export), "--to", str(args.to)]
        subprocess.run(command + (["--only", args.only] if args.only else []), check=True, cwd=REPO)
    os.chdir(REPO)
    refresh_ledger()
    rerender_all()
    refresh_backtest()
    refresh_claims_table()


if __name__ == "__main__":
    main()
