"""`harness report --reference-curves`: a published learning curve beside our runs of its task
and method, with each seed's first success judged against the reference's first successes."""

from __future__ import annotations

import pytest
import yaml

from harness.errors import UserError
from harness.report.build import ReportOptions, build_report
from harness.report.reference_curves import load_reference_curves, verdict
from tests.test_report_helpers import write_run

POINTS = (0, 10000, 40000, 80000)
CURVE = {
    "task": "lift",
    "method": "sac",
    "label": "a published SAC",
    "source": "a synthetic reference",
    "horizon": 500,
    "return": {80000: [100.0, 200.0], 10000: [5.0, 10.0]},
    "first_success": [50000, 30000],
}


def _file(tmp_path, curves):
    path = tmp_path / "reference_curves.yaml"
    path.write_text(yaml.safe_dump(curves))
    return path


def test_the_verdict_compares_a_first_success_with_the_references_latest():
    firsts = (30000, 50000)
    assert verdict(40000, 80000, firsts) == "learns as the reference does"
    assert verdict(50000, 80000, firsts) == "learns as the reference does"
    assert verdict(60000, 80000, firsts) == "learns later than the reference"
    assert verdict(None, 80000, firsts) == "no success by 80,000 env steps (the reference: every seed by 50,000)"
    assert verdict(None, 40000, firsts) == "not run as far as the reference's first successes"


def test_the_report_tabulates_and_draws_each_seed_beside_the_reference(tmp_path):
    results = tmp_path / "records"
    write_run(results, "sac", "lift", 0, (0.0, 0.0, 0.1, 0.3), budget="credibility", points=POINTS, horizon=100)
    write_run(results, "sac", "lift", 1, (0.0, 0.0, 0.0, 0.0), budget="credibility", points=POINTS, horizon=100)
    write_run(results, "her", "lift", 0, (0.0, 0.0, 0.0, 0.0), budget="credibility", points=POINTS, horizon=100)  # no curve of its own
    opts = ReportOptions(results=results, out=tmp_path / "out", reps=200, reference_curves=_file(tmp_path, [CURVE]))
    report = build_report(opts)
    table = report.files["tables/reference_lift_sac.md"].decode()
    seed0 = next(line for line in table.splitlines() if line.startswith("| seed 0"))
    seed1 = next(line for line in table.splitlines() if line.startswith("| seed 1"))
    # return = 10 x success (write_run), per step over the run's horizon of 100; the band over 500
    assert seed0 == "| seed 0 | 40,000 | 80,000: 0.030, 30% | 0.200–0.400 @ 80,000 | learns as the reference does |"
    assert seed1 == "| seed 1 | none | 80,000: 0.000, 0% | 0.200–0.400 @ 80,000 | no success by 80,000 env steps (the reference: every seed by 50,000) |"
    assert "first successes at 30,000, 50,000 env steps" in table
    assert {"figures/reference_lift_sac.png", "figures/reference_lift_sac.pdf", "tables/reference_lift_sac.tex"} <= set(report.files)
    assert not any("reference_lift_her" in f for f in report.files)
    assert "## Published reference curves" in report.files["index.md"].decode()
    firsts = {(r["x"], r["value"]) for r in report.rows if r["item"] == "reference_curve" and r["metric"] == "first_success_env_steps"}
    assert (0, 40000.0) in firsts and any(x == 1 and v != v for x, v in firsts)  # seed 1: NaN, no success


def test_without_the_option_there_is_no_such_section(tmp_path):
    results = tmp_path / "records"
    write_run(results, "sac", "lift", 0, (0.0, 0.0, 0.1, 0.3), budget="credibility", points=POINTS, horizon=100)
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=200))
    assert not any("reference_" in f for f in report.files)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"return": {10000: [10.0, 5.0]}}, "lowest 10 is above highest 5"),
        ({"horizon": 0}, "horizon: 0 must be a whole number >= 1"),
        ({"first_success": []}, "first_success: must list"),
        ({"colour": "red"}, "unknown colour"),
        ({"return": {10000: [1.0]}}, "must be [lowest, highest]"),
        ({"return": {10000: ["a", 2.0]}}, "'a' is not a finite number"),
    ],
)
def test_a_malformed_curve_is_a_one_line_error_naming_what_is_wrong(tmp_path, change, message):
    with pytest.raises(UserError, match="curve 1") as caught:
        load_reference_curves(_file(tmp_path, [CURVE | change]))
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_a_missing_file_or_a_repeated_curve_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        load_reference_curves(tmp_path / "absent.yaml")
    with pytest.raises(UserError, match="one curve per"):
        load_reference_curves(_file(tmp_path, [CURVE, CURVE]))
    path = _file(tmp_path, [CURVE])
    assert [c.first_success for c in load_reference_curves(path)] == [(30000, 50000)]
