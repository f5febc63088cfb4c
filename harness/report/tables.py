"""A table model (rows x columns of estimates) rendered as Markdown and as LaTeX (booktabs).

A cell is an `Estimate` (printed as `mean [low, high]`, its 95% CI itself: intervals of a few
seeds are often asymmetric, e.g. 33.3 [0.0, 50.0]), a `TextCell` (already formatted),
or None: no runs, printed "—" (LaTeX "---") with a footnote; nothing is ever filled in. An
estimate over fewer seeds than expected carries an inline flag `[n=3/5]` (LaTeX
`\\textsuperscript{n=3/5}`) and a footnote. The best mean of a column is bold (ties at the
printed precision are all bold) when at least two rows of that column have numbers and they
are not all equal.

With paper values (`--compare-paper`), each column with any paper value becomes three:
ours, the paper's number in the paper's own form (`mean ± CI`, headed "paper ±"), and the
difference ours - paper (same units).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from harness.report.learning_verdicts import MARK
from harness.report.statistics import Estimate

MISSING_MD = "—"
MISSING_TEX = "---"

_LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}


def escape_latex(text: str) -> str:
    return "".join(_LATEX_SPECIALS.get(ch, ch) for ch in str(text))


def escape_markdown(text: str) -> str:
    return str(text).replace("|", r"\|")


@dataclass(frozen=True)
class TextCell:
    md: str
    tex: str


@dataclass(frozen=True)
class Note:
    md: str
    tex: str


@dataclass(frozen=True)
class Column:
    key: str
    label: str
    label_tex: str
    higher_is_better: bool | None = True  # None: never bold
    decimals: int = 1


@dataclass(frozen=True)
class Row:
    key: str
    label: str
    label_tex: str


@dataclass
class Table:
    key: str  # file stem in reports/tables/
    title: str
    row_header: str
    columns: list[Column]
    rows: list[Row]
    cells: dict[tuple[str, str], Estimate | TextCell | None]
    expected_n: int | None = None
    latex_label: str = ""
    caption_tex: str = ""
    notes: list[Note] = field(default_factory=list)
    paper: dict[tuple[str, str], tuple[float, float | None]] | None = None  # (row, col) -> (mean, ci)
    ci_note: bool = True
    missing_note: Note | None = None  # replaces the default "—: no finished runs" footnote

    # --- cells
    def cell(self, row: str, column: str) -> Estimate | TextCell | None:
        return self.cells.get((row, column))

    def flagged(self, est: Estimate) -> bool:
        return self.expected_n is not None and est.n < self.expected_n

    def bold_keys(self) -> set[tuple[str, str]]:
        bold: set[tuple[str, str]] = set()
        for column in self.columns:
            if column.higher_is_better is None:
                continue
            values = {}
            for row in self.rows:
                est = self.cell(row.key, column.key)
                if isinstance(est, Estimate) and not math.isnan(est.value):
                    values[row.key] = round(est.value, column.decimals)
            if len(values) < 2 or len(set(values.values())) == 1:  # nothing to single out
                continue
            best = max(values.values()) if column.higher_is_better else min(values.values())
            bold |= {(r, column.key) for r, v in values.items() if v == best}
        return bold

    def compared_columns(self) -> set[str]:
        if self.paper is None:
            return set()
        return {c for (_, c) in self.paper}

    def any_missing(self) -> bool:
        return any(self.cell(r.key, c.key) is None for r in self.rows for c in self.columns)

    def flag_counts(self) -> list[int]:
        return sorted({e.n for e in self.cells.values() if isinstance(e, Estimate) and self.flagged(e)})

    def any_single_seed(self) -> bool:
        return any(isinstance(e, Estimate) and not e.has_ci for e in self.cells.values())


# --- formatting
def format_number(value: float, decimals: int) -> str:
    return f"{value:.{decimals}f}"


def format_estimate(est: Estimate, decimals: int) -> str:
    """`mean [low, high]` (the same text in Markdown and LaTeX); `mean` alone without an interval."""
    text = format_number(est.value, decimals)
    if est.has_ci:
        text += f" [{format_number(est.low, decimals)}, {format_number(est.high, decimals)}]"
    return text


def _cell_md(table: Table, row: Row, column: Column, bold: set[tuple[str, str]]) -> str:
    cell = table.cell(row.key, column.key)
    if cell is None:
        return MISSING_MD
    if isinstance(cell, TextCell):
        return escape_markdown(cell.md)
    text = format_estimate(cell, column.decimals)
    if (row.key, column.key) in bold:
        text = f"**{text}**"
    if table.flagged(cell):
        text += f" [n={cell.n}/{table.expected_n}]"
    return text


def _cell_tex(table: Table, row: Row, column: Column, bold: set[tuple[str, str]]) -> str:
    cell = table.cell(row.key, column.key)
    if cell is None:
        return MISSING_TEX
    if isinstance(cell, TextCell):
        return cell.tex
    text = format_estimate(cell, column.decimals)
    if (row.key, column.key) in bold:
        text = f"\\textbf{{{text}}}"
    if table.flagged(cell):
        text += f"\\textsuperscript{{n={cell.n}/{table.expected_n}}}"
    return text


def _paper_cells(table: Table, row: Row, column: Column) -> tuple[tuple[str, str], tuple[str, str]]:
    """((paper md, paper tex), (difference md, difference tex))."""
    assert table.paper is not None
    paper = table.paper.get((row.key, column.key))
    if paper is None:
        return (MISSING_MD, MISSING_TEX), (MISSING_MD, MISSING_TEX)
    mean, ci = paper
    d = column.decimals
    paper_md = format_number(mean, d) + (f" ± {format_number(ci, d)}" if ci is not None else "")
    paper_tex = format_number(mean, d) + (f" $\\pm$ {format_number(ci, d)}" if ci is not None else "")
    ours = table.cell(row.key, column.key)
    if not isinstance(ours, Estimate):
        return (paper_md, paper_tex), (MISSING_MD, MISSING_TEX)
    diff = f"{ours.value - mean:+.{d}f}"
    return (paper_md, paper_tex), (diff, f"${diff}$")


def _notes(table: Table) -> list[Note]:
    notes: list[Note] = []
    if table.ci_note and any(isinstance(e, Estimate) and e.has_ci for e in table.cells.values()):
        notes.append(
            Note(
                "[low, high]: the 95% stratified-bootstrap CI (rliable, percentile) of the mean over seeds; seeds are the runs; unrounded bounds are in results.csv.",
                r"[low, high]: the 95\% stratified-bootstrap CI (rliable, percentile) of the mean over seeds; seeds are the runs; unrounded bounds are in results.csv.",
            )
        )
    if table.any_single_seed():
        notes.append(Note("A cell of a single seed has no [low, high] (no interval from one run).", "A cell of a single seed has no [low, high] (no interval from one run)."))
    for n in table.flag_counts():
        notes.append(
            Note(
                f"[n={n}/{table.expected_n}]: only {n} of the expected {table.expected_n} seeds finished for this cell; its numbers are over those {n}.",
                f"n={n}/{table.expected_n}: only {n} of the expected {table.expected_n} seeds finished for this cell; its numbers are over those {n}.",
            )
        )
    if table.any_missing():
        notes.append(table.missing_note or Note("—: no finished runs for this cell; nothing is filled in.", "---: no finished runs for this cell; nothing is filled in."))
    if any(MARK in r.label for r in table.rows):
        text = f"{MARK}: not shown to learn in this harness (its credibility run, reports/credibility/README.md); the index page says why."
        notes.append(Note(text, text.replace(MARK, r"$^\dagger$")))
    if table.paper is not None:
        notes.append(
            Note(
                "paper ±: the paper's value in the paper's own form, mean ± its CI (reports/paper_values.yaml; — where the paper has none); Δ: ours minus the paper's mean, in the column's units.",
                r"paper $\pm$: the paper's value in the paper's own form, mean $\pm$ its CI (reports/paper\_values.yaml; --- where the paper has none); $\Delta$: ours minus the paper's mean, in the column's units.",
            )
        )
    return notes + table.notes


# --- Markdown
def render_markdown(table: Table, heading: str = "###") -> str:
    bold = table.bold_keys()
    compared = table.compared_columns()
    header = [escape_markdown(table.row_header)]
    align = [":--"]
    for column in table.columns:
        header.append(escape_markdown(column.label))
        align.append("--:")
        if column.key in compared:
            header += [f"{escape_markdown(column.label)} paper ±", f"{escape_markdown(column.label)} Δ"]
            align += ["--:", "--:"]
    lines = [f"{heading} {table.title}", "", "| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    for row in table.rows:
        cells = [escape_markdown(row.label)]
        for column in table.columns:
            cells.append(_cell_md(table, row, column, bold))
            if column.key in compared:
                (paper_md, _), (diff_md, _) = _paper_cells(table, row, column)
                cells += [paper_md, diff_md]
        lines.append("| " + " | ".join(cells) + " |")
    notes = _notes(table)
    if notes:
        lines.append("")
        lines += [f"- {note.md}" for note in notes]
    return "\n".join(lines) + "\n"


# --- LaTeX
def render_latex(table: Table) -> str:
    bold = table.bold_keys()
    compared = table.compared_columns()
    spec = "l"
    top = [f"\\textbf{{{escape_latex(table.row_header)}}}"]
    sub: list[str] = [""]
    rules: list[str] = []
    position = 2
    for column in table.columns:
        if column.key in compared:
            spec += "ccc"
            top.append(f"\\multicolumn{{3}}{{c}}{{\\textbf{{{column.label_tex}}}}}")
            sub += ["ours", r"paper $\pm$", r"$\Delta$"]
            rules.append(f"\\cmidrule(lr){{{position}-{position + 2}}}")
            position += 3
        else:
            spec += "c"
            top.append(f"\\textbf{{{column.label_tex}}}")
            sub.append("")
            position += 1
    lines = [
        f"% {table.title} -- generated by `harness report` from the run records; do not edit.",
        "% Needs \\usepackage{booktabs}.",
        "\\begin{table}[ht]",
        "\\centering",
        "\\small",
        "\\setlength{\\tabcolsep}{3pt}",
        f"\\begin{{tabular}}{{{spec}}}",
        "\\toprule",
        " & ".join(top) + " \\\\",
    ]
    if compared:
        lines.append(" ".join(rules))
        lines.append(" & ".join(sub) + " \\\\")
    lines.append("\\midrule")
    for row in table.rows:
        cells = [row.label_tex]
        for column in table.columns:
            cells.append(_cell_tex(table, row, column, bold))
            if column.key in compared:
                (_, paper_tex), (_, diff_tex) = _paper_cells(table, row, column)
                cells += [paper_tex, diff_tex]
        lines.append(" & ".join(cells) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}"]
    notes = _notes(table)
    if notes:
        lines.append("\\par\\smallskip")
        lines.append("{\\footnotesize " + " ".join(note.tex for note in notes) + "\\par}")
    lines.append(f"\\caption{{{table.caption_tex or escape_latex(table.title)}}}")
    if table.latex_label:
        lines.append(f"\\label{{{table.latex_label}}}")
    lines.append("\\end{table}")
    return "\n".join(lines) + "\n"
