"""Search spaces: YAML checks, resolution against a method's config and budget, the
one-at-a-time grid, and the E²DT space covering the paper's sensitivity claims."""

import json
from pathlib import Path

import pytest

from harness.errors import UserError
from harness.protocol.budget import get_budget
from harness.sweep.one_at_a_time import BASELINE, grid_distributions, one_at_a_time_points
from harness.sweep.space import load_space, read_space_file, resolve_param

SWEEPS = Path(__file__).resolve().parents[1] / "sweeps"


def write(tmp_path, text):
    path = tmp_path / "space.yaml"
    path.write_text(text)
    return path


def test_bc_smoke_space_resolves_against_bc_config():
    space = load_space(SWEEPS / "bc_smoke_test.yaml", "bc", "toy_reach", "smoke")
    assert list(space.params) == ["lr", "explore_std", "hidden"]
    lr, std, hidden = (space.params[k] for k in ("lr", "explore_std", "hidden"))
    assert (lr.kind, lr.log, lr.low, lr.high) == ("float", True, 1e-4, 1e-2)
    assert std.kind == "float" and hidden.kind == "categorical" and hidden.choices == (16, 32)
    assert space.defaults == {"lr": 0.001, "explore_std": 0.1, "hidden": 32}  # hidden: bc.yaml's smoke value
    assert space.fingerprint() == load_space(SWEEPS / "bc_smoke_test.yaml", "bc", "toy_reach", "smoke").fingerprint()


def test_one_at_a_time_points_vary_one_param_and_skip_the_default():
    space = load_space(SWEEPS / "bc_smoke_test.yaml", "bc", "toy_reach", "smoke")
    points = one_at_a_time_points(space)
    assert points[0].varied == BASELINE and points[0].params == space.defaults
    # lr: 2 values, explore_std: 2 values, hidden: 16 (32 is the default: not run twice)
    assert [(p.varied, p.params[p.varied]) for p in points[1:]] == [("lr", 1e-4), ("lr", 1e-2), ("explore_std", 0.0), ("explore_std", 0.3), ("hidden", 16)]
    for p in points[1:]:
        assert all(v == space.defaults[k] for k, v in p.params.items() if k != p.varied)
    dists = grid_distributions(space)
    assert set(dists["hidden"].choices) == {16, 32} and 0.001 in dists["lr"].choices


def test_e2dt_space_covers_the_paper_claims():
    raw = read_space_file(SWEEPS / "e2dt_sensitivity.yaml")
    assert raw["method"] == "e2dt" and raw["task"] == "nut_assembly"
    p = raw["params"]
    assert (p["k_over_n"]["low"], p["k_over_n"]["high"]) == (0.04, 0.30)
    assert (p["eta"]["low"], p["eta"]["high"]) == (0.3, 0.95)
    assert p["H"]["choices"] == [10, 20, 30, 50]
    assert raw["claims"]["k_over_n"]["stable"] == [0.08, 0.20] and raw["claims"]["eta"]["stable"] == [0.6, 0.8]
    for name in ("k_over_n", "eta"):  # the grid brackets the claimed stable interval on both sides
        lo, hi = raw["claims"][name]["stable"]
        grid = p[name]["grid"]
        assert lo in grid and hi in grid and min(grid) < lo and max(grid) > hi
    assert p["K"]["scale_by"] == "default" and p["K"]["grid"] == [0.5, 1.0, 1.5]


def test_e2dt_space_resolves_against_the_e2dt_config():
    for budget in ("smoke", "quick", "paper"):
        space = load_space(SWEEPS / "e2dt_sensitivity.yaml", "e2dt", "nut_assembly", budget)
        k_default = space.defaults["K"]
        assert space.params["K"].grid == tuple(max(1, round(m * k_default)) for m in (0.5, 1.0, 1.5))
        assert (space.params["K"].low, space.params["K"].high) == (max(1, round(0.5 * k_default)), max(1, round(1.5 * k_default)))
        assert one_at_a_time_points(space)[0].params == space.defaults
    paper = load_space(SWEEPS / "e2dt_sensitivity.yaml", "e2dt", "nut_assembly", "paper")
    assert paper.defaults["K"] == 10000  # the paper's midpoint: K in [5k, 15k]
    assert paper.params["K"].grid == (5000, 10000, 15000)


def test_the_medium_study_is_issue_32s_grid_at_medium():
    """sweeps/e2dt_sensitivity_medium.yaml: k/N {0.05, 0.1, 0.2, 0.3}, eta {0.3, 0.5, 0.7, 0.9} and
    the ends of the paper's [0.6, 0.8], H {5, 10, 20}, K {300, 600, 1200} updates at medium; 13
    distinct points, the baseline first."""
    space = load_space(SWEEPS / "e2dt_sensitivity_medium.yaml", "e2dt", "nut_assembly", "medium")
    assert space.defaults == {"k_over_n": 0.1, "eta": 0.7, "H": 10, "K": 600}
    points = one_at_a_time_points(space)
    assert points[0].params == space.defaults and len(points) == 13
    values = {name: sorted({p.params[name] for p in points}) for name in space.defaults}
    assert values == {"k_over_n": [0.05, 0.1, 0.2, 0.3], "eta": [0.3, 0.5, 0.6, 0.7, 0.8, 0.9], "H": [5, 10, 20], "K": [300, 600, 1200]}
    assert all(v == space.defaults[k] for p in points[1:] for k, v in p.params.items() if k != p.varied)


def test_scale_by_turns_fractions_into_budget_ints(monkeypatch):
    import harness.sweep.space as space_module

    monkeypatch.setattr(space_module, "parse_overrides", lambda method, pairs: tuple((p.split("=", 1)[0], json.loads(p.split("=", 1)[1])) for p in pairs))
    spec = {"scale_by": "online_steps", "low": 0.016667, "high": 0.05, "grid": [0.016667, 0.033333, 0.05]}
    paper = resolve_param("m", "K", spec, 10000, get_budget("paper"), "test")
    assert (paper.kind, paper.low, paper.high, paper.grid) == ("int", 5000, 15000, (5000, 10000, 15000))
    quick = resolve_param("m", "K", spec, 10000, get_budget("quick"), "test")
    assert (quick.low, quick.high, quick.grid) == (50, 150, (50, 100, 150))
    by_default = resolve_param("m", "K", {"scale_by": "default", "low": 0.5, "high": 1.5, "grid": [0.5, 1.0, 1.5]}, 300, get_budget("quick"), "test")
    assert (by_default.kind, by_default.low, by_default.high, by_default.grid) == ("int", 150, 450, (150, 300, 450))
    as_float = resolve_param("m", "x", {"scale_by": "default", "low": 0.5, "high": 2.0}, 0.1, get_budget("quick"), "test")
    assert (as_float.kind, as_float.low, as_float.high) == ("float", 0.05, 0.2)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("params: {lr: {low: 0.1}}", "needs both low and high"),
        ("params: {lr: {low: 0.1, high: 0.2, choices: [1]}}", "either low/high or choices"),
        ("params: {lr: {low: 0.3, high: 0.2}}", "low 0.3 must be below high 0.2"),
        ("params: {lr: {low: 0.1, high: 0.2, bins: 3}}", "unknown key\\(s\\) \\['bins'\\]"),
        ("params: {lr: {low: 0.1, high: 0.2, scale_by: horizon}}", "scale_by 'horizon'"),
        ("params: {lr: {low: 0.1, high: 0.2}}\nmode: random", "mode 'random'"),
        ("params: {nope: {low: 0.1, high: 0.2}}", "params.nope: unknown key for method 'bc'"),
        ("params: {hidden: {low: 8.5, high: 64}}", "hidden is an int key"),
        ("params: {train_on: {low: 1, high: 2}}", "sweep it with `choices`"),
        ("params: {lr: {low: 0.0001, high: 0.01, grid: [0.5]}}", "grid value 0.5 is outside"),
        ("params: {hidden: {choices: [16, 'big']}}", "expected int"),
        ("params: {lr: {low: 0.0001, high: 0.01}}\nfixed: {lr: 0.1}", "both swept and fixed"),
        ("params: {lr: {low: 0.0001, high: 0.01}}\nmethod: e2dt", "is a space for method 'e2dt'"),
        ("params: {lr: {low: 0.0001, high: 0.01}}\nclaims: {eta: {stable: [0.6, 0.8]}}", "claims.eta: not a swept param"),
    ],
)
def test_bad_spaces_are_one_line_user_errors(tmp_path, text, message):
    with pytest.raises(UserError, match=message):
        load_space(write(tmp_path, text), "bc", "toy_reach", "smoke")


def test_grid_mode_needs_grid_values_for_float_ranges(tmp_path):
    space = load_space(write(tmp_path, "params: {lr: {low: 0.0001, high: 0.01}, layers: {low: 1, high: 3}}"), "bc", "toy_reach", "smoke")
    assert space.params["layers"].grid == (1, 2, 3)  # a small int range is enumerated
    with pytest.raises(UserError, match="params lr of .* need a `grid:` list"):
        one_at_a_time_points(space)
