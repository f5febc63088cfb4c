"""Figures as deterministic PNG and PDF bytes (Agg canvas, matplotlib's default style, fixed
metadata: the same numbers give the same bytes). No pyplot state is touched: every figure
is a `matplotlib.figure.Figure` drawn on its own Agg canvas, with rliable's plot utilities
drawing onto axes we pass in. Each method has one colour everywhere (layout.method_colour).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter

from harness.report.layout import method_colour, method_label
from harness.report.statistics import Estimate

PNG_DPI = 150
PARAM_LABELS = {"k_over_n": "k/N (selected subset / candidate pool)", "eta": "η (share of a batch from the selected subset)", "H": "H (window length, steps)", "K": "K (refresh period, updates)"}
_RC = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "svg.hashsalt": "harness-report",
    "pdf.fonttype": 42,
}  # TrueType in PDFs (IEEE PDF checks reject Type 3)


@dataclass(frozen=True)
class Curve:
    env_steps: np.ndarray
    iqm: np.ndarray  # percent
    low: np.ndarray
    high: np.ndarray
    n: int


@dataclass(frozen=True)
class ReturnCurves:
    """One method's mean returns on one task (online_phase.py): evaluations and binned rollouts."""

    eval_steps: np.ndarray
    eval_return: np.ndarray
    rollout_steps: np.ndarray  # the middle of each interval between evaluation points that has rollouts
    rollout_return: np.ndarray
    n: int  # seeds


def render(fig: Figure) -> tuple[bytes, bytes]:
    """(PNG bytes, PDF bytes) with fixed metadata."""
    FigureCanvasAgg(fig)
    png, pdf = io.BytesIO(), io.BytesIO()
    fig.savefig(png, format="png", dpi=PNG_DPI, metadata={"Software": None})
    fig.savefig(pdf, format="pdf", metadata={"Creator": None, "Producer": None, "CreationDate": None})
    return png.getvalue(), pdf.getvalue()


def _style():  # matplotlib's defaults, whatever the user's matplotlibrc says, plus our sizes
    return matplotlib.rc_context(rc={**{k: v for k, v in matplotlib.rcParamsDefault.items() if k != "backend"}, **_RC})


def _legend_handles(methods: Sequence[str]):
    from matplotlib.patches import Patch

    return [Patch(facecolor=method_colour(m), label=method_label(m)) for m in methods]


def _figure_legend(fig: Figure, handles: list, most: int, loc: str = "outside lower center") -> None:
    """A legend below the panels with up to `most` columns, fewer where its entries would be wider
    than the figure (a single panel with long variant labels), so that no label is cut off; the
    figure grows by the rows that adds, so that the panels keep their height."""
    ncol = min(len(handles), most)
    first_rows = math.ceil(len(handles) / max(ncol, 1))
    while True:
        legend = fig.legend(handles=handles, loc=loc, ncol=ncol, frameon=False)
        if ncol <= 1 or legend.get_window_extent().width <= fig.bbox.width:
            break
        legend.remove()
        ncol -= 1
    rows = math.ceil(len(handles) / max(ncol, 1))
    if rows > first_rows:
        width, height = fig.get_size_inches()
        row_height = legend.get_window_extent().height / rows / fig.dpi
        fig.set_size_inches(width, height + (rows - first_rows) * row_height)


def success_bars(title: str, tasks: Sequence[tuple[str, str]], methods: Sequence[str], cells: dict[tuple[str, str], Estimate | None], expected_n: int) -> tuple[bytes, bytes]:
    """Grouped bars: mean final success (%) per task and method, 95% CI whiskers; "—" marks a
    (task, method) without runs, "n=k" a bar over fewer seeds than expected."""
    with _style():
        fig = Figure(figsize=(max(6.0, 1.2 + 0.3 * len(tasks) * max(len(methods), 1)), 4.6), layout="constrained")
        ax = fig.add_subplot()
        width = 0.8 / max(len(methods), 1)
        for i, (task, _) in enumerate(tasks):
            if all(cells.get((m, task)) is None for m in methods):
                ax.text(i, 2.0, "no runs", ha="center", va="bottom", fontsize=9, color="0.4")
                continue
            for j, method in enumerate(methods):
                x = i - 0.4 + width * (j + 0.5)
                est = cells.get((method, task))
                if est is None:
                    ax.text(x, 1.0, "—", ha="center", va="bottom", fontsize=9, color="0.4")
                    continue
                yerr = None
                if est.has_ci:
                    yerr = [[float(est.value - est.low)], [float(est.high - est.value)]]  # lists: no NumPy scalar-conversion warning
                ax.bar([x], [est.value], width=width * 0.92, color=method_colour(method), yerr=yerr, capsize=3, error_kw={"elinewidth": 1.2, "ecolor": "black"})
                if est.n < expected_n:
                    top = est.high if est.has_ci else est.value
                    ax.text(x, top + 1.5, f"n={est.n}", ha="center", va="bottom", fontsize=7, rotation=90)
        ax.set_xticks(range(len(tasks)))
        ax.set_xticklabels([label for _, label in tasks])
        ax.set_xlim(-0.5, len(tasks) - 0.5)
        ax.set_ylim(0, 105)
        ax.set_ylabel("final success rate (%)")
        ax.set_xlabel("task")
        ax.set_title(title)
        ax.grid(True, axis="y", alpha=0.3)
        ax.set_axisbelow(True)
        ax.spines[["top", "right"]].set_visible(False)
        _figure_legend(fig, _legend_handles(methods), 5)
        return render(fig)


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 2) if n <= 4 else 3
    return math.ceil(n / cols), cols


def sample_efficiency(title: str, panels: Sequence[tuple[str, dict[str, Curve]]], methods: Sequence[str]) -> tuple[bytes, bytes]:
    """One panel per task: IQM success (%) over seeds vs online env steps, 95% CI bands."""
    from rliable import plot_utils

    rows, cols = _grid(len(panels))
    with _style():
        fig = Figure(figsize=(4.6 * cols, 3.4 * rows + 0.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        for ax, (task_title, curves) in zip(axes, panels, strict=False):
            present = [m for m in methods if m in curves]
            frames = curves[present[0]].env_steps if present else np.array([])
            for j, method in enumerate(present):
                c = curves[method]
                # earlier methods drawn wider, so identical curves still show every colour
                width = 1.5 + 2.5 * (len(present) - 1 - j) / max(len(present) - 1, 1)
                plot_utils.plot_sample_efficiency_curve(
                    c.env_steps,
                    {method_label(method): c.iqm},
                    {method_label(method): np.vstack([c.low, c.high])},
                    algorithms=[method_label(method)],
                    colors={method_label(method): method_colour(method)},
                    xlabel="online env steps",
                    ylabel="IQM success rate (%)",
                    ax=ax,
                    labelsize="medium",
                    ticklabelsize="small",
                    marker="o",
                    linewidth=width,
                    wrect=4,
                    hrect=4,
                )
            ax.set_title(task_title)
            ax.set_ylim(-3, 103)
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))
            if len(frames):
                ax.set_xlim(float(frames.min()), float(frames.max()) if frames.max() > frames.min() else float(frames.min()) + 1)
        for ax in axes[len(panels) :]:
            ax.set_visible(False)
        fig.suptitle(title)
        _figure_legend(fig, _legend_handles(methods), 5)
        return render(fig)


def rollout_vs_eval(title: str, panels: Sequence[tuple[str, dict[str, ReturnCurves]]], methods: Sequence[str]) -> tuple[bytes, bytes]:
    """One panel per task: per method, the mean evaluation return over seeds at each evaluation
    point (solid, markers) and the mean online rollout return per interval between evaluation
    points (dashed, same colour)."""
    from matplotlib.lines import Line2D

    rows, cols = _grid(len(panels))
    with _style():
        fig = Figure(figsize=(4.6 * cols, 3.4 * rows + 0.8), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        for ax, (task_title, curves) in zip(axes, panels, strict=False):
            for method in [m for m in methods if m in curves]:
                c = curves[method]
                colour = method_colour(method)
                ax.plot(c.eval_steps, c.eval_return, "-o", color=colour, linewidth=1.8, markersize=4)
                ax.plot(c.rollout_steps, c.rollout_return, "--x", color=colour, linewidth=1.5, markersize=5)
            ax.set_title(task_title)
            ax.set_xlabel("online env steps")
            ax.set_ylabel("episode return (mean over seeds)")
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))
            ax.grid(True, alpha=0.3)
            ax.spines[["top", "right"]].set_visible(False)
        for ax in axes[len(panels) :]:
            ax.set_visible(False)
        fig.suptitle(title)
        handles = _legend_handles(methods) + [
            Line2D([], [], color="0.3", linestyle="-", marker="o", markersize=4, label="evaluation"),
            Line2D([], [], color="0.3", linestyle="--", marker="x", markersize=5, label="online rollouts (binned)"),
        ]
        _figure_legend(fig, handles, 5)
        return render(fig)


def performance_profile(title: str, taus: np.ndarray, profiles: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], methods: Sequence[str]) -> tuple[bytes, bytes]:
    """Fraction of runs (seeds x tasks) whose final success exceeds tau, with 95% CI bands."""
    from rliable import plot_utils

    with _style():
        fig = Figure(figsize=(6.4, 4.2), layout="constrained")
        ax = fig.add_subplot()
        labels = {method_label(m): m for m in methods}
        plot_utils.plot_performance_profiles(
            {label: profiles[m][0] for label, m in labels.items()},
            taus * 100,
            performance_profile_cis={label: (profiles[m][1], profiles[m][2]) for label, m in labels.items()},
            colors={label: method_colour(m) for label, m in labels.items()},
            xlabel=r"success-rate threshold $\tau$ (%)",
            ylabel=r"fraction of runs with success > $\tau$",
            ax=ax,
            labelsize="medium",
            ticklabelsize="small",
            xticks=[0, 25, 50, 75, 100],
            wrect=4,
            hrect=4,
        )
        ax.set_title(title)
        fig.legend(handles=_legend_handles(methods), loc="outside right center", frameon=False)
        return render(fig)


def interval_estimates(title: str, methods: Sequence[str], estimates: dict[str, tuple[Estimate, Estimate]], xlabel: str) -> tuple[bytes, bytes]:
    """Aggregate IQM and mean per method: the 95% CI as a bar, the point estimate as a tick."""
    with _style():
        fig = Figure(figsize=(7.0, 0.9 + 0.42 * len(methods)), layout="constrained")
        axes = fig.subplots(1, 2, sharey=True)
        for k, (ax, name) in enumerate(zip(axes, ("IQM", "Mean"), strict=True)):
            for y, method in enumerate(methods):
                est = estimates[method][k]
                if est.has_ci:
                    ax.barh(y, est.high - est.low, left=est.low, height=0.6, color=method_colour(method), alpha=0.75)
                ax.vlines(est.value, y - 0.32, y + 0.32, color="black", linewidth=1.5)
            ax.set_title(name)
            ax.set_xlabel(xlabel)
            ax.set_xlim(-2, 102)
            ax.grid(True, axis="x", alpha=0.3)
            ax.spines[["top", "right", "left"]].set_visible(False)
        axes[0].set_yticks(range(len(methods)))
        axes[0].set_yticklabels([method_label(m) for m in methods])
        axes[0].invert_yaxis()
        axes[1].tick_params(left=False)
        fig.suptitle(title)
        return render(fig)


def probability_of_improvement(title: str, reference: str, others: Sequence[str], estimates: dict[str, Estimate]) -> tuple[bytes, bytes]:
    """P(reference > Y) per other method Y: the 95% CI as a bar in Y's colour, the point
    estimate as a black dot (visible even when the CI has no width)."""
    with _style():
        fig = Figure(figsize=(6.4, 1.0 + 0.45 * len(others)), layout="constrained")
        ax = fig.add_subplot()
        for y, other in enumerate(others):
            est = estimates[other]
            if est.has_ci:
                ax.barh(y, max(est.high - est.low, 0.004), left=est.low, height=0.6, color=method_colour(other), alpha=0.75)
            ax.plot([est.value], [y], "o", color="black", markersize=5)
        ax.axvline(0.5, color="0.4", linestyle="--", linewidth=1)
        ax.set_yticks(range(len(others)))
        ax.set_yticklabels([f"vs {method_label(o)}" for o in others])
        ax.invert_yaxis()
        ax.set_xlim(0, 1)
        ax.set_xticks([0.0, 0.25, 0.5, 0.75, 1.0])
        ax.set_xlabel(f"P({method_label(reference)} > Y): chance that a seed of {method_label(reference)} beats a seed of Y")
        ax.grid(True, axis="x", alpha=0.3)
        ax.spines[["top", "right", "left"]].set_visible(False)
        ax.set_title(title)
        return render(fig)


def sensitivity(title: str, panels: Sequence[tuple[str, list[tuple[float, Estimate]]]], default_values: dict[str, float | None]) -> tuple[bytes, bytes]:
    """Mean final success (%) of E²DT vs each swept parameter, 95% CI whiskers."""
    rows, cols = _grid(len(panels))
    with _style():
        fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        for ax, (param, points) in zip(axes, panels, strict=False):
            xs = np.array([x for x, _ in points], dtype=float)
            ys = np.array([e.value for _, e in points])
            lo = np.array([e.value - e.low if e.has_ci else 0.0 for _, e in points])
            hi = np.array([e.high - e.value if e.has_ci else 0.0 for _, e in points])
            ax.errorbar(xs, ys, yerr=np.vstack([lo, hi]), fmt="o-", color=method_colour("e2dt"), capsize=3, linewidth=1.5)
            default = default_values.get(param)
            if default is not None:
                ax.axvline(default, color="0.5", linestyle="--", linewidth=1, label="default")
                ax.legend(loc="best", frameon=False)
            ax.set_xlabel(PARAM_LABELS.get(param, param))
            ax.set_ylabel("final success rate (%)")
            ax.set_ylim(-3, 103)
            ax.grid(True, alpha=0.3)
            ax.spines[["top", "right"]].set_visible(False)
        for ax in axes[len(panels) :]:
            ax.set_visible(False)
        fig.suptitle(title)
        return render(fig)


def reference_curve(
    title: str,
    reference_label: str,
    method: str,
    seeds: Sequence[tuple[int, np.ndarray, np.ndarray, np.ndarray]],
    band: tuple[np.ndarray, np.ndarray, np.ndarray],
    reference_firsts: Sequence[int],
) -> tuple[bytes, bytes]:
    """Two panels over online env steps: evaluation return per step (each seed a line, the
    reference's lowest–highest over its seeds a grey band) and success (%, each seed a line; the
    reference seeds' first successes as dotted verticals). `seeds`: (seed, env steps, return per
    step, success %); `band`: (env steps, lowest, highest) return per step."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    markers = "osD^v<>p*h"
    colour = method_colour(method)
    with _style():
        fig = Figure(figsize=(9.2, 3.9), layout="constrained")
        ret, succ = fig.subplots(1, 2)
        steps, low, high = band
        ret.fill_between(steps, low, high, color="0.75", alpha=0.6, linewidth=0)
        ret.plot(steps, low, color="0.55", linewidth=0.8)
        ret.plot(steps, high, color="0.55", linewidth=0.8)
        for first in reference_firsts:
            succ.axvline(first, color="0.45", linestyle=":", linewidth=1.0)
        for i, (seed, env_steps, per_step, success) in enumerate(seeds):
            marker = markers[i % len(markers)]
            ret.plot(env_steps, per_step, "-" + marker, color=colour, linewidth=1.5, markersize=4, label=f"seed {seed}")
            succ.plot(env_steps, success, "-" + marker, color=colour, linewidth=1.5, markersize=4)
        ret.set_ylabel("evaluation return per step")
        succ.set_ylabel("success rate (%)")
        succ.set_ylim(-3, 103)
        for ax in (ret, succ):
            ax.set_xlabel("online env steps")
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))
            ax.grid(True, alpha=0.3)
            ax.spines[["top", "right"]].set_visible(False)
        fig.suptitle(title)
        handles = [
            *[Line2D([], [], color=colour, marker=markers[i % len(markers)], markersize=4, label=f"{method_label(method)}, seed {seed}") for i, (seed, *_) in enumerate(seeds)],
            Patch(facecolor="0.75", edgecolor="0.55", label=f"{reference_label}: range over its seeds"),
            Line2D([], [], color="0.45", linestyle=":", label="its seeds' first successes"),
        ]
        _figure_legend(fig, handles, 3)
        return render(fig)
