"""What the paper's tables are: their rows, columns and labels, and one colour per method.

Task and method names are the harness's registry names; labels are the paper's (Markdown
and LaTeX). Methods found in the records that the paper does not have (e.g. `bc`, `sac`) get
rows after the paper's, in name order, and a colour derived from their name, so every figure
of every report draws a method in the same colour. Two such names whose colours collide in one
report (variants, e.g. two MAPLE settings) are told apart there (`distinct_colours`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

from harness.report.learning_verdicts import mark_of

PAPER_METHODS: tuple[str, ...] = ("dt", "her", "synther", "maple", "relo", "skilltree", "e2dt")
ABLATION_METHODS: tuple[str, ...] = ("e2dt", "e2dt-quality-only", "e2dt-diversity-only", "dt")
# The Decision-Transformer family (methods/dt: one learner, different samplers): their train.csv
# online rows are the DT's stochastic rollouts, read by the online-phase section
DT_FAMILY: tuple[str, ...] = ("dt", "e2dt", "e2dt-quality-only", "e2dt-diversity-only", "relo")
REFERENCE_METHOD = "e2dt"  # probability of improvement is of this method over each other one
# A footnote under every table with a number of the method (what its cells count, where it differs
# from the other methods' reading)
METHOD_NOTES: dict[str, str] = {
    "maple": "MAPLE: env steps are low-level simulator steps, the unit of every other method: a primitive of n steps spends n of the online budget, and the budget cuts a primitive that would run past it (methods/README.md, MAPLE).",
}

_METHOD_LABELS: dict[str, tuple[str, str]] = {  # name -> (Markdown, LaTeX)
    "dt": ("DT", "DT"),
    "her": ("HER", "HER"),
    "synther": ("SynthER", "SynthER"),
    "maple": ("MAPLE", "MAPLE"),
    "relo": ("ReLo", "ReLo"),
    "skilltree": ("SkillTree", "SkillTree"),
    "e2dt": ("E²DT", r"E$^{2}$DT"),
    "e2dt-quality-only": ("E²DT Quality-Only", r"E$^{2}$DT Quality-Only"),
    "e2dt-diversity-only": ("E²DT Diversity-Only", r"E$^{2}$DT Diversity-Only"),
    "bc": ("BC", "BC"),
    "sac": ("SAC", "SAC"),
}

# Table III's row labels (the paper's), by method.
ABLATION_LABELS: dict[str, tuple[str, str]] = {
    "e2dt": ("E²DT (Full)", r"E$^{2}$DT (Full)"),
    "e2dt-quality-only": ("Quality-Only", r"\quad Quality-Only"),
    "e2dt-diversity-only": ("Diversity-Only", r"\quad Diversity-Only"),
    "dt": ("Uniform Replay", r"\quad Uniform Replay"),
}

# A fixed method -> colour map (colour-blind-safe first, then the remaining tab10 colours).
_METHOD_COLOURS: dict[str, str] = {
    "e2dt": "#d62728",  # red: the paper's method stands out
    "dt": "#1f77b4",
    "her": "#ff7f0e",
    "synther": "#2ca02c",
    "maple": "#9467bd",
    "relo": "#8c564b",
    "skilltree": "#e377c2",
    "e2dt-quality-only": "#bcbd22",
    "e2dt-diversity-only": "#17becf",
    "bc": "#7f7f7f",
    "sac": "#000000",
}
_EXTRA_COLOURS: tuple[str, ...] = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#e6550d", "#31a354", "#756bb1", "#636363")


@dataclass(frozen=True)
class TaskColumn:
    task: str  # registry name
    label: str  # the paper's column label


@dataclass(frozen=True)
class SuiteTable:
    """One of the paper's per-task success tables (or the ManiSkill figure)."""

    key: str  # output file stem and results.csv `item`
    group: str  # the task group, used for aggregates, profiles and curves
    title: str
    paper_label: str  # the LaTeX \label in the paper ("" if the paper has none)
    columns: tuple[TaskColumn, ...]
    paper_task_suffix: str = ""  # a column's task is the paper value's task plus this (the real-arm table: "_real")


TABLE_I = SuiteTable(
    "table1_robosuite",
    "robosuite",
    "Table I: RoboSuite mean success (%)",
    "tab:sim_robosuite",
    (TaskColumn("block_stack", "BlockStack"), TaskColumn("nut_assembly", "NutAsm"), TaskColumn("door_open", "DoorOpen"), TaskColumn("pick_place", "PickPlace")),
)
# Table II's tasks exist twice: as simulated twins (`high_shelf`, `stacking`, `target_grasp`: a MuJoCo
# myCobot 280 model, labelled "sim twin") and on the real arm (`<task>_real`, tasks/mycobot/README.md). Their
# rows are never mixed: each has its own table, both beside the paper's Table II under --compare-paper.
TABLE_II = SuiteTable(
    "table2_real_robot",
    "real_robot",
    "Table II: real-robot tasks, sim twin (MuJoCo myCobot 280 model, not the real arm): mean success (%)",
    "tab:real_robot",
    (TaskColumn("high_shelf", "High-Shelf (sim twin)"), TaskColumn("stacking", "Stacking (sim twin)"), TaskColumn("target_grasp", "Target Grasp (sim twin)")),
)
TABLE_II_REAL = SuiteTable(
    "table2_real_robot_arm",
    "real_robot_arm",
    "Table II: real-robot tasks on the real myCobot 280: mean success (%)",
    "tab:real_robot",
    (TaskColumn("high_shelf_real", "High-Shelf"), TaskColumn("stacking_real", "Stacking"), TaskColumn("target_grasp_real", "Target Grasp")),
    paper_task_suffix="_real",
)
MANISKILL = SuiteTable(
    "maniskill_success",
    "maniskill",
    "ManiSkill2 mean success (%) (the paper's figure fig:sim_maniskill)",
    "fig:sim_maniskill",
    (
        TaskColumn("pick_cube", "PickCube"),
        TaskColumn("pick_ycb", "PickYCB"),
        TaskColumn("peg_insertion", "PegInsertion (for PickYCB)"),
        TaskColumn("stack_cube", "StackCube"),
        TaskColumn("turn_faucet", "TurnFaucet"),
        TaskColumn("rotate_valve", "RotateValve (for TurnFaucet)"),
    ),
)
# The paper's ManiSkill tasks whose assets (YCB, PartNet-Mobility) a machine may lack, and the task
# that stands in for each (tasks/README.md): the figure and its table show the one of the two that
# has runs (both when neither has: build.maniskill_columns), the claims use the paper's task when it
# has runs and the stand-in otherwise
MANISKILL_STAND_INS: dict[str, str] = {"pick_ycb": "peg_insertion", "turn_faucet": "rotate_valve"}
SUITES: tuple[SuiteTable, ...] = (TABLE_I, TABLE_II, TABLE_II_REAL, MANISKILL)
OTHER_GROUP = "other"
ABLATION_TASK = "nut_assembly"

GROUP_TITLES: dict[str, str] = {"robosuite": "RoboSuite", "real_robot": "real-robot tasks (sim twin)", "real_robot_arm": "real robot (myCobot 280)", "maniskill": "ManiSkill2", OTHER_GROUP: "other tasks"}


def group_of(task: str) -> str:
    for suite in SUITES:
        if any(c.task == task for c in suite.columns):
            return suite.group
    return OTHER_GROUP


def base_method(method: str) -> str:
    """`e2dt[is_exponent=0.5]` (a `--variants` row) -> `e2dt`; a plain name -> itself."""
    return method.split("[", 1)[0]


def is_dt_family(method: str) -> bool:
    """dt, e2dt, its ablations and relo, and their `--variants` rows."""
    return base_method(method) in DT_FAMILY


def variant_row_name(method: str, overrides: dict) -> str:
    """The row name of a `--set` variant under `harness report --variants`: method[key=value,...]."""
    return f"{method}[{','.join(f'{k}={v}' for k, v in sorted(overrides.items()))}]"


def method_order(methods: set[str] | list[str] | tuple[str, ...]) -> list[str]:
    """The paper's methods in the paper's order, then the ablations, then the rest by name; a
    variant row (`method[key=value]`) right after its method, variants by name."""
    known = [m for m in PAPER_METHODS + ABLATION_METHODS[1:3]]
    rank = {m: i for i, m in enumerate(known)}
    return sorted(set(methods), key=lambda m: (rank.get(base_method(m), len(known)), base_method(m), m != base_method(m), m))


def task_order(tasks: set[str] | list[str]) -> list[str]:
    known = [c.task for s in SUITES for c in s.columns if c.task in tasks]
    return known + sorted(set(tasks) - set(known))


def _variant_suffix(method: str) -> str:
    return f" ({method.split('[', 1)[1].rstrip(']')})" if "[" in method else ""


def method_label(method: str) -> str:
    """The paper's label (a variant's --set values after it); a dagger on a row whose learning
    verdict is not shown to learn (learning_verdicts.py)."""
    base = base_method(method)
    return plain_method_label(base) + mark_of(base, method) + _variant_suffix(method)


def plain_method_label(method: str) -> str:
    """The paper's label of a method name (no variant, no mark)."""
    return _METHOD_LABELS.get(method, (method, ""))[0]


def method_label_tex(method: str) -> str:
    from harness.report.tables import escape_latex

    base = base_method(method)
    label = _METHOD_LABELS.get(base)
    return (label[1] if label else escape_latex(base)) + (r"$^\dagger$" if mark_of(base, method) else "") + escape_latex(_variant_suffix(method))


def task_label(task: str) -> str:
    for suite in SUITES:
        for column in suite.columns:
            if column.task == task:
                return column.label
    return task


_REPORT_COLOURS: ContextVar[dict[str, str] | None] = ContextVar("report_colours", default=None)  # set by distinct_colours


def _hashed_slot(method: str) -> int:
    return int(hashlib.sha256(method.encode()).hexdigest(), 16) % len(_EXTRA_COLOURS)


def method_colour(method: str) -> str:
    if method in _METHOD_COLOURS:
        return _METHOD_COLOURS[method]
    return (_REPORT_COLOURS.get() or {}).get(method) or _EXTRA_COLOURS[_hashed_slot(method)]


@contextmanager
def distinct_colours(methods: Iterable[str]) -> Iterator[None]:
    """While a report renders: its rows outside the fixed map keep their hashed colour unless an
    earlier one (in name order) took it; then they take the next free extra colour. Deterministic
    in the set of rows; with more such rows than extra colours, the rest keep their hashed ones."""
    assigned: dict[str, str] = {}
    for method in sorted(set(methods) - set(_METHOD_COLOURS)):
        slot = _hashed_slot(method)
        free = [_EXTRA_COLOURS[(slot + i) % len(_EXTRA_COLOURS)] for i in range(len(_EXTRA_COLOURS))]
        assigned[method] = next((c for c in free if c not in assigned.values()), free[0])
    token = _REPORT_COLOURS.set(assigned)
    try:
        yield
    finally:
        _REPORT_COLOURS.reset(token)
