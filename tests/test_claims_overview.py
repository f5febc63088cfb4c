"""tools/claims_overview.py: README.md's claims table merges the committed reports' verdicts, each
claim from the first report (in the order given) that measured it."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))

from claims_overview import overview  # noqa: E402

HEADER = "| Claim (the paper's table, task: claim) | paper (better vs worse) | ours (better vs worse, means) | seeds | P(claim holds) [95% CI] | MDE at 80% power, points | verdict |"


def _report(root: Path, name: str, budget: str, rows: list[tuple[str, str]]) -> Path:
    report = root / name
    (report / "tables").mkdir(parents=True)
    (report / "records" / budget).mkdir(parents=True)
    lines = ["### The paper's claims, one by one", "", HEADER, "|:--|--:|--:|--:|--:|--:|--:|"]
    lines += [f"| {label} | — | — | — | — | — | **{verdict}** |" for label, verdict in rows]
    (report / "tables" / "paper_claims.md").write_text("\n".join(lines + ["", "- a note"]) + "\n", encoding="utf-8")
    return report


def _counts(lines: list[str]) -> dict[str, list[str]]:
    return {cells[0]: cells[1:] for cells in ([c.strip() for c in line.strip("|").split("|")] for line in lines[2:])}


def test_each_claim_comes_from_the_first_report_that_measured_it(tmp_path):
    first = _report(
        tmp_path,
        "a",
        "medium",
        [
            ("Table I — NutAsm: E²DT > DT (success %)", "not detected"),
            ("Table I — NutAsm: E²DT > HER† (success %)", "not measured"),
            ("ManiSkill figure — TurnFaucet: E²DT > DT (success %)", "not measured"),
            ("Sensitivity: performance remains stable for η in [0.6, 0.8]", "not run"),
        ],
    )
    second = _report(
        tmp_path,
        "b",
        "quick",
        [
            ("Table I — NutAsm: E²DT > DT (success %)", "reproduces"),  # measured first in a: a's verdict stands
            ("Table I — NutAsm: E²DT > HER† (success %)", "reversed"),  # a did not measure it: b's
            ("ManiSkill figure — TurnFaucet (on rotate_valve): E²DT > DT (success %)", "reversed"),  # the same claim on its stand-in
            ("Sensitivity: performance remains stable for η in [0.6, 0.8]", "holds"),
        ],
    )
    rows = _counts(overview([first, second]))
    # columns: claims, reproduces, not detected, reversed, too few seeds, not measured, judged in
    assert rows["Table I — NutAsm"][:6] == ["2", "0", "1", "1", "0", "0"]
    assert rows["Table I — NutAsm"][6].count("(`medium`)") == 1 and rows["Table I — NutAsm"][6].count("(`quick`)") == 1
    assert rows["ManiSkill figure — TurnFaucet"][:6] == ["1", "0", "0", "1", "0", "0"]
    assert rows["Sensitivity statements"][:6] == ["1", "1", "0", "0", "0", "0"]
    assert set(rows) == {"Table I — NutAsm", "ManiSkill figure — TurnFaucet", "Sensitivity statements"}
    # the other order: b's verdicts first
    assert _counts(overview([second, first]))["Table I — NutAsm"][:6] == ["2", "1", "0", "1", "0", "0"]


def test_a_claim_no_report_measured_stays_not_measured(tmp_path):
    only = _report(tmp_path, "a", "medium", [("Table II — Stacking (sim twin): E²DT > DT (success %)", "not measured")])
    assert _counts(overview([only]))["Table II — Stacking (sim twin)"] == ["1", "0", "0", "0", "0", "1", "—"]


def test_a_report_without_claims_or_with_an_unknown_verdict_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="paper_claims.md does not exist"):
        overview([tmp_path / "missing"])
    odd = _report(tmp_path, "a", "medium", [("Table I — NutAsm: E²DT > DT (success %)", "maybe")])
    with pytest.raises(SystemExit, match="has verdict 'maybe'; expected one of reproduces"):
        overview([odd])
