"""`harness report`: registered in harness/cli.py with `app.command("report")(report_command)`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from harness.report.statistics import DEFAULT_REPS


def report_command(
    results: Annotated[Path, typer.Option(help="results folder holding the run records")] = Path("results"),
    out: Annotated[Path, typer.Option(help="where the report is written (index.md, tables/, figures/, results.csv)")] = Path("reports"),
    tasks: Annotated[str | None, typer.Option(help="only these tasks, comma-separated (default: every task found)")] = None,
    methods: Annotated[str | None, typer.Option(help="only these methods, comma-separated (default: every method found)")] = None,
    budget: Annotated[str | None, typer.Option(help="budget profile of the runs to report (default: the only one found)")] = None,
    compare_paper: Annotated[bool, typer.Option("--compare-paper", help="put the paper's value and the difference beside ours (reports/paper_values.yaml)")] = False,
    threshold: Annotated[float, typer.Option(help="success rate (fraction) for the env-steps-to-threshold table, e.g. 0.5 = 50%")] = 0.5,
    expected_seeds: Annotated[int, typer.Option(help="seeds expected per cell; cells with fewer are flagged n=k/N")] = 5,
    reps: Annotated[int, typer.Option(help="stratified-bootstrap replicates per confidence interval")] = DEFAULT_REPS,
    variants: Annotated[bool, typer.Option("--variants", help="show every --set variant (e.g. e2dt with --set is_exponent=0.5) as a row of its own in the main tables")] = False,
    paper_values: Annotated[Path | None, typer.Option(help="paper values file (default: <out>/paper_values.yaml, else the checkout's reports/paper_values.yaml)")] = None,
    reference_curves: Annotated[Path | None, typer.Option(help="published learning curves (YAML) to draw beside the runs of their task and method, e.g. reports/credibility/reference_curves.yaml")] = None,
    learning_verdicts: Annotated[Path | None, typer.Option(help="baselines' credibility verdicts (YAML): a method not shown to learn gets a dagger wherever it is named (default: the checkout's reports/credibility/verdicts.yaml, when it exists)")] = None,
) -> None:
    """Regenerate the paper's tables and curves from the finished run records, with rliable statistics."""
    from rich.console import Console

    from harness.report.build import ReportOptions, write_report
    from harness.report.records import split_names

    opts = ReportOptions(
        results=results,
        out=out,
        tasks=split_names(tasks),
        methods=split_names(methods),
        budget=budget,
        compare_paper=compare_paper,
        threshold=threshold,
        expected_seeds=expected_seeds,
        reps=reps,
        paper_values=paper_values,
        reference_curves=reference_curves,
        learning_verdicts=learning_verdicts,
        variants=variants,
    )
    report = write_report(opts)
    console = Console()
    for line in report.skipped:
        console.print(f"skipped {opts.results / line}", soft_wrap=True, highlight=False, markup=False)
    tables = sum(1 for f in report.files if f.startswith("tables/") and f.endswith(".md"))
    figures = sum(1 for f in report.files if f.startswith("figures/") and f.endswith(".png"))
    console.print(f"report: {tables} table(s), {figures} figure(s), {len(report.rows)} numbers in {out / 'results.csv'}; read {out / 'index.md'} first")
