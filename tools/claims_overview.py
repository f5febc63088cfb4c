"""Maintainer tool: one table of the paper's claims over several committed reports.

    python tools/claims_overview.py [REPORT ...]     # default: README_REPORTS below

Each report judges the claims its own records measure (tables/paper_claims.md, rendered by
`harness report --compare-paper`). This takes every claim's verdict from the first report, in the
order given, that measured it (any verdict but "not measured"), and counts the verdicts per claim
group, naming the reports each group's measured claims came from and their budgets. README.md's table "Which of the
paper's claims reproduce" is this table (tools/refresh_reports.py writes it, tests/test_doc_numbers.py
checks it). A ManiSkill claim judged on a stand-in task ("ManiSkill figure — TurnFaucet (on
rotate_valve)") is the same claim as the unqualified one. Not part of the harness: it reads rendered
markdown tables, which only this repository's reports are known to have.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from harness.report.paper_claims import VERDICTS, statement_column  # noqa: E402

CLAIMS_HEADER = "| Claim (the paper's table, task: claim) |"
STATEMENTS_GROUP = "Sensitivity statements"
# README.md's table: v2 first, then the reports of the figures and the study it does not run, the quick sim twins last
README_REPORTS = ("reports/reference", "reports/maniskill", "reports/sensitivity", "reports/sim_twin")
STAND_IN = re.compile(r" \(on [a-z_]+\)(?=:)")


def table_rows(lines: list[str], header_start: str) -> list[list[str]]:
    """The body rows (cells stripped) of the first markdown table in `lines` whose header line starts so."""
    start = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def report_verdicts(report: Path) -> dict[str, tuple[str, str]]:
    """A report's claims: claim label (stand-in note removed) -> (group, summary column of its verdict)."""
    path = report / "tables" / "paper_claims.md"
    if not path.is_file():
        raise SystemExit(f"error: {path} does not exist (render the report with --compare-paper)")
    claims: dict[str, tuple[str, str]] = {}
    for row in table_rows(path.read_text(encoding="utf-8").splitlines(), CLAIMS_HEADER):
        label, verdict = STAND_IN.sub("", row[0]), row[-1].strip("*")
        if label.startswith("Sensitivity: "):
            claims[label] = (STATEMENTS_GROUP, statement_column(verdict))
        else:
            if verdict not in VERDICTS:
                raise SystemExit(f"error: {path}: claim {label!r} has verdict {verdict!r}; expected one of {', '.join(VERDICTS)}")
            claims[label] = (label.split(": ")[0], verdict)
    return claims


def overview(reports: list[Path]) -> list[str]:
    """The merged summary as markdown table lines; reports are named relative to the repository."""
    verdicts = {report: report_verdicts(report) for report in reports}
    labels = list(dict.fromkeys(label for claims in verdicts.values() for label in claims))
    groups: dict[str, dict[str, int]] = {}
    sources: dict[str, list[Path]] = {}
    for label in labels:
        found = [(report, claims[label]) for report, claims in verdicts.items() if label in claims]
        group = found[0][1][0]
        measured = next(((report, v[1]) for report, v in found if v[1] != "not measured"), None)
        counts = groups.setdefault(group, dict.fromkeys(VERDICTS, 0))
        counts["not measured" if measured is None else measured[1]] += 1
        if measured is not None and measured[0] not in sources.setdefault(group, []):
            sources[group].append(measured[0])
    lines = [
        "| Claims of | claims | " + " | ".join(VERDICTS) + " | judged in |",
        "|:--|--:|" + "--:|" * len(VERDICTS) + ":--|",
    ]
    for group, counts in groups.items():
        where = ", ".join(f"[{_name(r)}]({_name(r)}/) ({_budgets(r)})" for r in sources.get(group, [])) or "—"
        lines.append(f"| {group} | {sum(counts.values())} | " + " | ".join(str(counts[v]) for v in VERDICTS) + f" | {where} |")
    return lines


def _budgets(report: Path) -> str:
    """The budget profiles a report's records ran at (records/<budget>/...)."""
    names = sorted(p.name for p in (report / "records").iterdir() if p.is_dir()) if (report / "records").is_dir() else []
    return ", ".join(f"`{n}`" for n in names) or "no records"


def _name(report: Path) -> str:
    path = report.resolve()
    return path.relative_to(REPO).as_posix() if path.is_relative_to(REPO) else path.as_posix()


def main(argv: list[str] | None = None) -> None:
    args = (sys.argv[1:] if argv is None else argv) or [str(REPO / r) for r in README_REPORTS]
    print("\n".join(overview([Path(a) for a in args])))


if __name__ == "__main__":
    main()
