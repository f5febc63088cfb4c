"""One colour per report row: the fixed map for the paper's methods, a hashed extra colour for the
rest, and, while a report renders, no two of its rows sharing one (harness/report/layout.py
`distinct_colours`)."""

from __future__ import annotations

import itertools

from harness.report.layout import _EXTRA_COLOURS, _METHOD_COLOURS, _hashed_slot, distinct_colours, method_colour


def _colliding_variants() -> tuple[str, str]:
    """Two MAPLE variants whose hashed colours are the same (found, not assumed)."""
    names = [f"maple[task_entropy_scale={i / 100:g}]" for i in range(1, 41)]
    for a, b in itertools.combinations(names, 2):
        if _hashed_slot(a) == _hashed_slot(b):
            return a, b
    raise AssertionError("no two of 40 names share one of 10 colours")


def test_rows_whose_hashed_colours_collide_get_distinct_colours_in_one_report():
    a, b = _colliding_variants()
    assert method_colour(a) == method_colour(b)  # outside a report: by name alone
    rows = ["dt", "e2dt", "maple", a, b]
    with distinct_colours(rows):
        colours = [method_colour(m) for m in rows]
        assert len(set(colours)) == len(rows)
        assert method_colour(min(a, b)) == _EXTRA_COLOURS[_hashed_slot(a)]  # the first in name order keeps its own
        assert [method_colour(m) for m in ("dt", "e2dt", "maple")] == [_METHOD_COLOURS[m] for m in ("dt", "e2dt", "maple")]
    assert method_colour(a) == method_colour(b)  # the report's assignment ends with it


def test_rows_that_do_not_collide_keep_their_hashed_colours():
    rows = ["sac", "maple[primitive_reward=sum]", "bc"]
    with distinct_colours(rows):
        assert [method_colour(m) for m in rows] == [_METHOD_COLOURS["sac"], _EXTRA_COLOURS[_hashed_slot(rows[1])], _METHOD_COLOURS["bc"]]


def test_more_rows_than_extra_colours_reuse_none_until_all_are_taken():
    rows = [f"dt[seed_offset={i}]" for i in range(len(_EXTRA_COLOURS) + 2)]
    with distinct_colours(rows):
        colours = [method_colour(m) for m in sorted(rows)]
    assert set(colours[: len(_EXTRA_COLOURS)]) == set(_EXTRA_COLOURS)
