"""reports/paper_values.yaml: well-formed, and every value equal to the number the paper prints,
every cell of the three tables typed. The paper's three tables are kept verbatim in
tests/data/paper_tables.tex, so the check runs everywhere (CI has no copy of the paper); where the
paper's LaTeX source is present, each of those blocks must occur in it unchanged."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from harness.report.layout import ABLATION_METHODS, PAPER_METHODS, TABLE_I, TABLE_II
from harness.report.paper_values import DEFAULT_FILE, load_paper_values

ROOT = Path(__file__).resolve().parents[1]
PAPER_NAME = "000_f48482a1f031058c.txt"
CANDIDATES = [Path(os.environ["HARNESS_PAPER_TEX"])] if os.environ.get("HARNESS_PAPER_TEX") else []
CANDIDATES += [ROOT / "paper" / PAPER_NAME, ROOT.parent / "shared" / "paper" / PAPER_NAME]
TABLES_FILE = ROOT / "tests" / "data" / "paper_tables.tex"
LABELS = ("tab:sim_robosuite", "tab:real_robot", "tab:ablation_nut")


def test_paper_values_file_is_complete_and_uses_registry_names():
    values = load_paper_values(DEFAULT_FILE)
    by_table = {}
    for v in values:
        by_table.setdefault(v.table, []).append(v)
    assert {t: len(vs) for t, vs in by_table.items()} == {"tab:sim_robosuite": 28, "tab:real_robot": 21, "tab:ablation_nut": 12}
    assert {(v.method, v.task) for v in by_table["tab:sim_robosuite"]} == {(m, c.task) for m in PAPER_METHODS for c in TABLE_I.columns}
    assert {(v.method, v.task) for v in by_table["tab:real_robot"]} == {(m, c.task) for m in PAPER_METHODS for c in TABLE_II.columns}
    assert {(v.method, v.metric) for v in by_table["tab:ablation_nut"]} == {(m, k) for m in ABLATION_METHODS for k in ("success_pct", "redundancy_pct", "diversity")}
    assert all(v.ci is not None and v.ci > 0 for v in values)


def _clean(cell: str) -> str:
    cell = re.sub(r"\\textbf\{([^{}]*(?:\{[^{}]*\}[^{}]*)*)\}", r"\1", cell)
    cell = cell.replace(r"\quad", "").replace(r"\%", "%").replace(r"$\uparrow$", "").replace(r"$\downarrow$", "")
    return " ".join(cell.split())


def _latex_table(tex: str, label: str) -> tuple[list[str], dict[str, list[tuple[float, float]]]]:
    block = tex[: tex.index(f"\\label{{{label}}}")]
    body = block[block.rindex("\\begin{tabular}") :]
    header_part, rest = body.split("\\midrule", 1)
    header = [_clean(c) for c in header_part.split("\\toprule", 1)[1].split("\\\\")[0].split("&")]
    rows = {}
    for line in rest.split("\\bottomrule")[0].strip().splitlines():
        cells = [_clean(c) for c in line.strip().removesuffix("\\\\").split("&")]
        rows[cells[0]] = [tuple(float(x) for x in re.fullmatch(r"([\d.]+) \$\\pm\$ ([\d.]+)", c).groups()) for c in cells[1:]]
    return header[1:], rows


def test_paper_values_equal_the_papers_tables():
    tex = TABLES_FILE.read_text()
    values = load_paper_values(DEFAULT_FILE)
    checked = 0
    for label in LABELS:
        header, rows = _latex_table(tex, label)
        entries = [v for v in values if v.table == label]
        assert len(entries) == len(rows) * len(header), label
        for v in entries:
            mean, ci = rows[v.row][header.index(v.column)]
            assert (v.mean, v.ci) == (mean, ci), f"{label} row {v.row!r} column {v.column!r}: yaml {v.mean} ± {v.ci}, paper {mean} ± {ci}"
            checked += 1
    assert checked == 61


def test_the_kept_tables_are_the_papers_own():
    source = next((p for p in CANDIDATES if p.exists()), None)
    if source is None:
        pytest.skip(f"the paper's LaTeX source is not here (looked for {', '.join(map(str, CANDIDATES))}; set HARNESS_PAPER_TEX); the values were checked against {TABLES_FILE.name}")
    paper = source.read_text()
    blocks = [b.strip() for b in TABLES_FILE.read_text().split("\n\n") if b.strip().startswith("\\begin{tabular}")]
    assert len(blocks) == len(LABELS)
    for label, block in zip(LABELS, blocks, strict=True):
        assert block.endswith(f"\\label{{{label}}}") and block in paper, label
