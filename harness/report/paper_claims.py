"""Which of the paper's claims these records reproduce: one row per claim, its verdict from the records.

The claims are the paper's own (Section Experiments), each a comparison of two methods on one
task and one metric, the paper's two numbers beside ours:

- Table I (tab:sim_robosuite): on each RoboSuite task E²DT has the highest success, so one claim
  "E²DT > X" per other method X of the table.
- Table II (tab:real_robot): the same per real-robot task, tested on its sim twin (the paper
  measured the real arm; the twin is a MuJoCo model of it).
- Table III (tab:ablation_nut) and its text: on Nut Assembly E²DT (Full) has higher success than
  Quality-Only, Diversity-Only and Uniform Replay; "removing k-DPP increases redundancy" (Uniform
  Replay's redundancy above Full's); "quality-only collapses coverage" (Quality-Only's diversity
  below Full's).
- The ManiSkill figure (fig:sim_maniskill): "E²DT achieves higher final success ... across all
  four tasks": E²DT > DT per task (the figure's numbers are not in the paper's text, so none beside);
  PickYCB and TurnFaucet on their stand-ins (layout.MANISKILL_STAND_INS) when only those have runs.
- The sensitivity statements (the paper's ablation paragraph): k/N and η ranges where performance
  "remains stable", H's trade-off, K's balance, judged on the Sensitivity section's points on Nut
  Assembly (sweep runs and the default-variant runs at the default value): a stability statement
  holds when no two swept values inside its range differ detectably (every pair's P CI contains
  0.5: "stable as far as these runs can tell", not a proof of flatness), does not hold when a pair
  does, and cannot be judged with fewer than two values in the range. H's and K's statements are
  judged on the part the records measure, and say which part they do not:
  - H ("a larger H improves temporal consistency but may reduce the candidate pool's diversity"):
    the selection's diversity (records.py: each run's mean det(S_Y)^(1/k) over its online refreshes)
    at the smallest against the largest swept H; it holds in part when the diversity falls
    detectably (P(smallest H more diverse) CI above 0.5), does not hold when it rises. Each run's
    diversity is measured in its own windows' embedding and median bandwidth, so it compares
    how spread each run's selection is in its own terms, not distances in one space. The records
    hold no measure of temporal consistency.
  - K ("K in [5k, 15k] balances computation against buffer-drift tracking"): read as the k/N and
    η statements are, success stable for K in 0.5–1.5 × the default K of the records' runs (the
    paper's [5k, 15k] about its 10k; the sweep space's `claims:` read it so too); it holds in part
    when stable there, since the records hold no measure of buffer-drift tracking.

Verdict of "A better than B" on a metric: P(A better than B), rliable's probability of improvement
over the two methods' per-run values (final success_once; redundancy and diversity as Table III
reads them; lower-is-better metrics with their signs flipped), with its 95% stratified bootstrap CI:

- reproduces: the CI lies above 0.5;
- reversed: it lies below 0.5 (the records show the opposite);
- not detected: it contains 0.5; for success the minimum detectable effect at 80% power beside it
  (detectable.py: the two-level bootstrap over seeds and episodes), so "too small to see" can be
  told from "absent";
- too few seeds: a side has one run (no CI); not measured: a side has no finished run.

The same verdict rule as the headline's, so a Table I row against DT says what the headline says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np
import pandas as pd

from harness.report.detectable import arm_variance
from harness.report.headline import interval_text
from harness.report.layout import ABLATION_TASK, MANISKILL, MANISKILL_STAND_INS, TABLE_I, TABLE_II, method_label, method_label_tex
from harness.report.model import Report, ReportOptions
from harness.report.paper_values import PaperValue, lookup
from harness.report.power import minimum_detectable_effect
from harness.report.sensitivity import SensitivityData
from harness.report.statistics import Estimate, probability_of_improvement, side_of_half
from harness.report.tables import Column, Note, Row, Table, TextCell, escape_latex

SECTION = "Which of the paper's claims reproduce"
SUBJECT = "e2dt"
VERDICTS = ("reproduces", "not detected", "reversed", "too few seeds", "not measured")
# metric -> (runs column, factor to the paper's unit, higher is better, unit word)
METRICS: dict[str, tuple[str, float, bool, str]] = {
    "success_pct": ("final_success", 100.0, True, "success %"),
    "redundancy_pct": ("redundancy", 100.0, False, "redundancy %"),
    "diversity": ("diversity", 1.0, True, "diversity"),
}
# The paper's sensitivity statements (its ablation paragraph), by the swept parameter they are about
SENSITIVITY_STATEMENTS: tuple[tuple[str, str], ...] = (
    ("k_over_n", "performance remains stable for k/N in [0.08, 0.20]"),
    ("eta", "performance remains stable for η in [0.6, 0.8]"),
    ("H", "a larger H improves temporal consistency but may reduce the candidate pool's diversity"),
    ("K", "K in [5k, 15k] balances computation against buffer-drift tracking"),
)
STABLE_RANGES: dict[str, tuple[float, float]] = {"k_over_n": (0.08, 0.20), "eta": (0.6, 0.8)}
K_STABLE_MULTIPLES = (0.5, 1.5)  # K's range as multiples of its default: the paper's [5k, 15k] about its 10k
# what the records do not measure of the statements judged in part
UNMEASURED: dict[str, str] = {"H": "temporal consistency is not measured", "K": "buffer-drift tracking is not measured"}
# a statement's verdict -> the summary column it counts in ("holds in part": the unmeasured part keeps it from reproducing)
STATEMENT_COLUMNS = {"holds": "reproduces", "does not hold": "reversed", "not detected": "not detected", "too few seeds": "too few seeds"}

@dataclass(frozen=True)
class Claim:
    group: str  # "Table I — NutAsm", ...
    task: str
    better: str  # the method the paper puts ahead
    worse: str
    metric: str  # a METRICS key
    paper_better: float | None  # the paper's two values, when it prints them
    paper_worse: float | None


def paper_claims(paper: list[PaperValue]) -> list[Claim]:
    """Every pairwise claim of Tables I, II and III and the ManiSkill figure, in the paper's order."""
    claims: list[Claim] = []
    for suite, table, name in ((TABLE_I, "tab:sim_robosuite", "Table I"), (TABLE_II, "tab:real_robot", "Table II")):
        values = lookup(paper, table, "success_pct")
        others = list(dict.fromkeys(v.method for v in paper if v.table == table and v.method != SUBJECT))
        for column in suite.columns:
            ours = values.get((SUBJECT, column.task))
            for other in others:
                theirs = values.get((other, column.task))
                claims.append(Claim(f"{name} — {column.label}", column.task, SUBJECT, other, "success_pct", _mean(ours), _mean(theirs)))
    ablation = {metric: lookup(paper, "tab:ablation_nut", metric) for metric in METRICS}
    for better, worse, metric in (
        (SUBJECT, "e2dt-quality-only", "success_pct"),
        (SUBJECT, "e2dt-diversity-only", "success_pct"),
        (SUBJECT, "dt", "success_pct"),
        (SUBJECT, "dt", "redundancy_pct"),
        (SUBJECT, "e2dt-quality-only", "diversity"),
    ):
        values = ablation[metric]
        claims.append(Claim("Table III — NutAsm", ABLATION_TASK, better, worse, metric, _mean(values.get((better, ABLATION_TASK))), _mean(values.get((worse, ABLATION_TASK)))))
    stand_ins = set(MANISKILL_STAND_INS.values())
    for column in MANISKILL.columns:
        if column.task not in stand_ins:
            claims.append(Claim(f"ManiSkill figure — {column.label}", column.task, SUBJECT, "dt", "success_pct", None, None))
    return claims


def on_stand_in(claim: Claim, main: pd.DataFrame) -> Claim:
    """A ManiSkill claim on a task without runs, moved to its stand-in task when that has runs."""
    stand_in = MANISKILL_STAND_INS.get(claim.task)
    if stand_in is None or (main["task"] == claim.task).any() or not (main["task"] == stand_in).any():
        return claim
    return replace(claim, group=f"{claim.group} (on {stand_in})", task=stand_in)


def _mean(value: PaperValue | None) -> float | None:
    return None if value is None else value.mean


@dataclass(frozen=True)
class Judged:
    claim: Claim
    verdict: str
    n_better: int
    n_worse: int
    mean_better: float  # ours, in the paper's unit (NaN without runs)
    mean_worse: float
    p: Estimate | None  # P(better side better), None without runs on both sides
    mde: float  # success claims: points at 80% power (NaN otherwise or below 2 seeds a side)


def judge(claim: Claim, main: pd.DataFrame, reps: int) -> Judged:
    column, factor, higher, _ = METRICS[claim.metric]
    task_runs = main[main["task"] == claim.task]
    sides = [task_runs[task_runs["method"] == m] for m in (claim.better, claim.worse)]
    values = [side[column].to_numpy(dtype=float) for side in sides]
    values = [v[~np.isnan(v)] for v in values]
    n_better, n_worse = values[0].size, values[1].size
    means = [factor * float(v.mean()) if v.size else math.nan for v in values]
    if not n_better or not n_worse:
        return Judged(claim, "not measured", n_better, n_worse, *means, None, math.nan)
    sign = 1.0 if higher else -1.0
    p = probability_of_improvement(sign * values[0].reshape(-1, 1), sign * values[1].reshape(-1, 1), reps)
    mde = math.nan
    if claim.metric == "success_pct" and n_better >= 2 and n_worse >= 2:
        arms = [arm_variance(side, reps) for side in sides]
        mde = 100.0 * minimum_detectable_effect(arms[0][3], arms[0][0], arms[1][3], arms[1][0])
    verdict = {None: "too few seeds", "above": "reproduces", "below": "reversed", "contains": "not detected"}[side_of_half(p)]
    return Judged(claim, verdict, n_better, n_worse, *means, p, mde)


@dataclass(frozen=True)
class Statement:
    param: str
    text: str
    verdict: str  # not run / holds / holds in part: ... / does not hold: ... / not detected: ... / too few seeds / cannot be judged: ...
    runs_at: dict[float, list[float]]  # the values judged (in the range) -> their runs' final success %


def judge_statement(
    param: str,
    text: str,
    runs_at: dict[float, list[float]] | None,
    reps: int,
    diversity_at: dict[float, list[float]] | None = None,
    default: float | None = None,
) -> Statement:
    """A stability statement ("performance remains stable for p in [lo, hi]") holds when no two swept
    values in the range differ detectably (every pair's P CI contains 0.5), and does not hold when
    some pair does. K's is judged as one, on 0.5–1.5 × `default` (its default K), and holds in part;
    H's on `diversity_at` (value -> the runs' selection diversity), smallest against largest H.
    `runs_at`: the sweep's points on the ablation task (value -> the runs' final success %)."""
    if not runs_at:
        return Statement(param, text, "not run", {})
    if param == "H":
        return _judge_h(text, runs_at, diversity_at or {}, reps)
    if param == "K":
        if default is None:
            return Statement(param, text, "cannot be judged: the records' runs hold no default K", {})
        low, high = K_STABLE_MULTIPLES[0] * default, K_STABLE_MULTIPLES[1] * default
    else:
        low, high = STABLE_RANGES[param]
    inside = {v: r for v, r in runs_at.items() if low - 1e-9 <= v <= high + 1e-9}
    if len(inside) < 2:
        return Statement(param, text, f"cannot be judged: {len(inside)} swept value(s) in [{low:g}, {high:g}], stability needs two", inside)
    if min(len(r) for r in inside.values()) < 2:
        return Statement(param, text, "too few seeds", inside)
    for a, b in combinations(sorted(inside), 2):
        p = probability_of_improvement(np.array(inside[b]).reshape(-1, 1), np.array(inside[a]).reshape(-1, 1), reps)
        if side_of_half(p) in ("above", "below"):
            return Statement(param, text, f"does not hold: {a:g} and {b:g} differ, P({b:g} better) = {p.value:.2f} [{p.low:.2f}, {p.high:.2f}]", inside)
    if param == "K":
        return Statement(param, text, f"holds in part: success stable for K in [{low:g}, {high:g}] ({K_STABLE_MULTIPLES[0]:g}–{K_STABLE_MULTIPLES[1]:g} × the default {default:g}); {UNMEASURED['K']}", inside)
    return Statement(param, text, "holds", inside)


def _judge_h(text: str, runs_at: dict[float, list[float]], diversity_at: dict[float, list[float]], reps: int) -> Statement:
    """"A larger H ... may reduce the candidate pool's diversity": the selection's diversity at the
    smallest swept H against the largest; temporal consistency is not measured."""
    values = sorted(v for v in diversity_at if diversity_at[v])
    if len(values) < 2:
        return Statement("H", text, f"cannot be judged: diversity at {len(values)} swept value(s) of H, the comparison needs two; {UNMEASURED['H']}", runs_at)
    small, large = values[0], values[-1]
    if min(len(diversity_at[small]), len(diversity_at[large])) < 2:
        return Statement("H", text, "too few seeds", runs_at)
    p = probability_of_improvement(np.array(diversity_at[small]).reshape(-1, 1), np.array(diversity_at[large]).reshape(-1, 1), reps)
    means = f"{np.mean(diversity_at[small]):.3f} at H = {small:g}, {np.mean(diversity_at[large]):.3f} at {large:g}"
    odds = f"P(H = {small:g} more diverse) = {p.value:.2f} [{p.low:.2f}, {p.high:.2f}]"
    verdict = {
        "above": f"holds in part: the selection's diversity falls with H ({means}, {odds}); {UNMEASURED['H']}",
        "below": f"does not hold: the selection's diversity rises with H ({means}, {odds})",
        "contains": f"not detected: the selection's diversity ({means}, {odds}); {UNMEASURED['H']}",
    }.get(side_of_half(p), "too few seeds")
    return Statement("H", text, verdict, runs_at)


def statement_column(verdict: str) -> str:
    return STATEMENT_COLUMNS.get(verdict.split(":")[0], "not measured")


def _tex(text: str) -> str:
    return escape_latex(text).replace("—", "---").replace("η", r"$\eta$")


def _number(value: float | None, decimals: int) -> str:
    return "—" if value is None or math.isnan(value) else f"{value:.{decimals}f}"


def _claim_row(key: str, claim: Claim) -> Row:
    """A claim's row, e.g. "Table I — NutAsm: E²DT > DT (success %)"; a lower-is-better metric reads "<"."""
    _, _, higher, unit = METRICS[claim.metric]
    md = f"{claim.group}: {method_label(claim.better)} {'>' if higher else '<'} {method_label(claim.worse)} ({unit})"
    tex = f"{_tex(claim.group)}: {method_label_tex(claim.better)} {'$>$' if higher else '$<$'} {method_label_tex(claim.worse)} ({escape_latex(unit)})"
    return Row(key, md, tex)


def claims_sections(report: Report, sensitivity: SensitivityData, main: pd.DataFrame, opts: ReportOptions, paper: list[PaperValue]) -> None:
    """`sensitivity`: the Sensitivity section's points; `main`: the main-table runs (default variants under their names)."""
    claims = [on_stand_in(c, main) for c in paper_claims(paper)]
    claims = [c for c in claims if (opts.tasks is None or c.task in opts.tasks) and (opts.methods is None or {c.better, c.worse} <= set(opts.methods))]
    # the sensitivity statements are E²DT's alone: a report of e2dt's sweep (--methods e2dt) judges them
    on_ablation_task = opts.tasks is None or ABLATION_TASK in opts.tasks
    statements_apply = on_ablation_task and (opts.methods is None or "e2dt" in opts.methods)
    if not claims and not statements_apply:
        return
    judged = [judge(c, main, opts.reps) for c in claims]
    rows, cells = [], {}
    for i, j in enumerate(judged):
        c = j.claim
        key = f"{i:03d}"
        rows.append(_claim_row(key, c))
        decimals = 2 if c.metric == "diversity" else 1
        paper_text = "—" if c.paper_better is None else f"{_number(c.paper_better, decimals)} vs {_number(c.paper_worse, decimals)}"
        ours_text = f"{_number(j.mean_better, decimals)} vs {_number(j.mean_worse, decimals)}"
        p_text = "—" if j.p is None else interval_text(j.p, 2)
        cells[(key, "paper")] = TextCell(paper_text, _tex(paper_text))
        cells[(key, "ours")] = TextCell(ours_text, _tex(ours_text))
        cells[(key, "seeds")] = TextCell(f"{j.n_better} / {j.n_worse}", f"{j.n_better} / {j.n_worse}")
        cells[(key, "p")] = TextCell(p_text, _tex(p_text))
        cells[(key, "mde")] = TextCell(_number(j.mde, 1), _tex(_number(j.mde, 1)))
        cells[(key, "verdict")] = TextCell(f"**{j.verdict}**", j.verdict)
        versus = f"{c.worse}:{c.metric}"
        report.result("paper_claims", c.task, c.better, "probability_better", j.p, n=min(j.n_better, j.n_worse) if j.p is None else None, versus=versus)
        report.result("paper_claims", c.task, c.better, "mde_points_80_power", value=j.mde, n=min(j.n_better, j.n_worse), versus=versus)
    sweep = sensitivity.runs_at.get(ABLATION_TASK, {}) if on_ablation_task else {}
    diversity = sensitivity.diversity_at.get(ABLATION_TASK, {})
    default_k = sensitivity.defaults.get(ABLATION_TASK, {}).get("K")
    statements = [judge_statement(param, text, sweep.get(param), opts.reps, diversity.get(param), default_k if param == "K" else None) for param, text in SENSITIVITY_STATEMENTS]
    for st in statements:
        key = f"sensitivity/{st.param}"
        rows.append(Row(key, f"Sensitivity: {st.text}", f"Sensitivity: {_tex(st.text)}"))
        ours = ", ".join(f"{v:g}: {np.mean(r):.1f}" for v, r in st.runs_at.items()) or "—"
        seeds = " / ".join(str(len(r)) for r in st.runs_at.values()) or "—"
        for column, text in (("paper", "—"), ("ours", ours), ("seeds", seeds), ("p", "—"), ("mde", "—")):
            cells[(key, column)] = TextCell(text, _tex(text))
        cells[(key, "verdict")] = TextCell(f"**{st.verdict}**", _tex(st.verdict))
        for value, runs_at in st.runs_at.items():
            report.result("paper_claims", ABLATION_TASK, "e2dt", "sensitivity_success_pct", value=float(np.mean(runs_at)), n=len(runs_at), versus=st.param, x=value)
    claims_table = Table(
        key="paper_claims",
        title="The paper's claims, one by one",
        row_header="Claim (the paper's table, task: claim)",
        columns=[
            Column("paper", "paper (better vs worse)", "paper", None),
            Column("ours", "ours (better vs worse, means)", "ours", None),
            Column("seeds", "seeds", "seeds", None),
            Column("p", "P(claim holds) [95% CI]", r"P(claim) [95\% CI]", None),
            Column("mde", "MDE at 80% power, points", r"MDE, points", None),
            Column("verdict", "verdict", "verdict", None),
        ],
        rows=rows,
        cells=cells,
        ci_note=False,
        notes=[
            Note(
                "P(claim holds): rliable's probability of improvement of the method the paper puts ahead over the other, on per-run values (final success_once; Table III's redundancy and diversity per run), "
                "with its 95% stratified bootstrap CI. reproduces: the CI lies above 0.5; reversed: below 0.5; not detected: it contains 0.5 (MDE: the smallest success difference these seeds and episodes detect with 80% power); "
                "too few seeds: one run a side; not measured: no finished run of a side.",
                r"P(claim holds): rliable's probability of improvement of the method the paper puts ahead over the other, on per-run values (final success\_once; Table III's redundancy and diversity per run), "
                r"with its 95\% stratified bootstrap CI. reproduces: the CI lies above 0.5; reversed: below 0.5; not detected: it contains 0.5 (MDE: the smallest success difference these seeds and episodes detect with 80\% power); "
                r"too few seeds: one run a side; not measured: no finished run of a side.",
            ),
            Note(
                "Table II's claims are the paper's real-arm numbers tested on the sim twins; the ManiSkill figure's numbers are not in the paper's text (—).",
                r"Table II's claims are the paper's real-arm numbers tested on the sim twins; the ManiSkill figure's numbers are not in the paper's text (---).",
            ),
        ],
        missing_note=Note("—: nothing to show (no runs, or not a number the paper prints).", "---: nothing to show (no runs, or not a number the paper prints)."),
    )
    summary_section(report, judged, statements)  # first on the index page, the claims one by one after it
    report.table(
        SECTION,
        claims_table,
        "Every comparison the paper's Tables I–III and its ManiSkill figure claim, judged on these records by the headline's rule, and the paper's sensitivity statements with whether they were run.",
    )


def summary_section(report: Report, judged: list[Judged], statements: list[Statement]) -> None:
    """Per claim group, how many of its claims got each verdict; the sensitivity statements as one group."""
    groups: dict[str, dict[str, int]] = {}
    for j in judged:
        counts = groups.setdefault(j.claim.group, dict.fromkeys(VERDICTS, 0))
        counts[j.verdict] += 1
    if statements:
        counts = groups.setdefault("Sensitivity statements", dict.fromkeys(VERDICTS, 0))
        for st in statements:
            counts[statement_column(st.verdict)] += 1
    rows, cells = [], {}
    for group, counts in groups.items():
        rows.append(Row(group, group, _tex(group)))
        cells[(group, "claims")] = TextCell(str(sum(counts.values())), str(sum(counts.values())))
        for verdict in VERDICTS:
            cells[(group, verdict)] = TextCell(str(counts[verdict]), str(counts[verdict]))
        report.result("paper_claims_summary", group, SUBJECT, "claims", value=sum(counts.values()))
    table = Table(
        key="paper_claims_summary",
        title="The paper's claims: how many reproduce",
        row_header="Claims of",
        columns=[Column("claims", "claims", "claims", None)] + [Column(v, v, v, None) for v in VERDICTS],
        rows=rows,
        cells=cells,
        ci_note=False,
        notes=[
            Note(
                "Each claim and its numbers: tables/paper_claims.md. Sensitivity statements: reproduces counts those that hold, reversed those that do not, not detected those whose measured part shows no detectable difference, not measured those not run, not judged, or holding only in the part the records measure.",
                "Each claim and its numbers: tables/paper\\_claims.md. Sensitivity statements: reproduces counts those that hold, reversed those that do not, not detected those whose measured part shows no detectable difference, not measured those not run, not judged, or holding only in the part the records measure.",
            )
        ],
    )
    report.table(SECTION, table, "Per table of the paper (and per task), how many of its pairwise claims these records reproduce, do not detect, reverse, or cannot judge yet.")
