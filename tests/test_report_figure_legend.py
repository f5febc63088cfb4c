"""The report's figure legends show every label whole: a legend wider than its figure takes fewer
columns, and the figure grows by the rows that adds (harness/report/figures.py `_figure_legend`)."""

from __future__ import annotations

from matplotlib.figure import Figure
from matplotlib.patches import Patch

from harness.report.figures import _figure_legend, _style


def _handles(labels):
    return [Patch(facecolor="0.5", label=label) for label in labels]


def test_a_legend_too_wide_for_its_figure_takes_fewer_columns_and_the_figure_grows():
    labels = [f"MAPLE (primitive_reward=smdp,updates_per_env_step=0.{i})" for i in range(6)]
    with _style():  # the report's font sizes
        fig = Figure(figsize=(4.6, 4.0), layout="constrained")
        fig.subplots()
        _figure_legend(fig, _handles(labels), 5)
    (legend,) = fig.legends
    assert legend.get_window_extent().width <= fig.bbox.width
    assert legend._ncols < 5  # noqa: SLF001 (matplotlib keeps the column count private)
    assert fig.get_size_inches()[1] > 4.0  # the rows it added, below unchanged panels
    assert [t.get_text() for t in legend.get_texts()] == labels


def test_a_legend_that_fits_keeps_its_columns_and_the_figure_its_size():
    with _style():
        fig = Figure(figsize=(9.2, 4.0), layout="constrained")
        fig.subplots()
        _figure_legend(fig, _handles(["DT", "E²DT", "SAC"]), 5)
    (legend,) = fig.legends
    assert legend._ncols == 3  # noqa: SLF001
    assert tuple(fig.get_size_inches()) == (9.2, 4.0)
