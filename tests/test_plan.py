"""`harness plan` (harness/plan/) on synthetic records with known variances: the design it picks
reaches 80 % ± 5 % power in simulation; its wall times follow the records' run profiles; bad
input is one line, exit 2."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from harness.cli import main
from harness.plan.arms import PRIOR, arm
from harness.plan.design import Comparison, cheapest, designs
from harness.plan.records import arm_records
from harness.plan.run_cost import RunProfile, borrow_missing, format_duration, makespan, run_profile
from harness.protocol.budget import get_budget
from harness.protocol.spec import RunSpec
from harness.report.power import design_power

MEDIUM = get_budget("medium")  # evaluations at 0, 3000, 6000 with 20 episodes
PROTOCOLS = {"nut_assembly": MEDIUM.to_dict()}  # the records here have no config.json: never compared
EPISODES = 20
# the known two-level models: (mean success, between-seed variance of the true rates)
TRUTH = {"dt": (0.25, 0.0036), "e2dt": (0.40, 0.0064)}
PROFILE = {"dt": (100.0, 200.0, 1.0), "e2dt": (150.0, 250.0, 1.0)}  # offline s, online s, evaluation s an episode


def _beta(mean: float, variance: float) -> tuple[float, float]:
    common = mean * (1 - mean) / variance - 1
    return mean * common, (1 - mean) * common


def _expected_counts(mean: float, between: float, seeds: int) -> list[int]:
    """Success counts (of EPISODES) of `seeds` runs in the beta-binomial's expected proportions
    (largest remainders): records whose moments are the model's, without sampling noise."""
    pmf = stats.betabinom.pmf(np.arange(EPISODES + 1), EPISODES, *_beta(mean, between))
    quota = pmf * seeds
    counts = np.floor(quota).astype(int)
    counts[np.argsort(counts - quota)[: seeds - counts.sum()]] += 1
    return [k for k, c in enumerate(counts) for _ in range(c)]


def _write_run(root, method: str, seed: int, successes: int) -> None:
    """A finished run's spec.json, status.json, summary.json and eval.csv, as the harness writes
    them, with the run profile PROFILE[method]: each evaluation takes EPISODES x its seconds an
    episode, the online phase its seconds split over the two online intervals."""
    spec = RunSpec(method, "nut_assembly", seed, "medium")
    folder = root / spec.run_id
    folder.mkdir(parents=True)
    offline, online, per_episode = PROFILE[method]
    rate, eval_s = successes / EPISODES, per_episode * EPISODES
    rows = ["env_steps,success_once,return,max_stage,episodes,eval_wall_s,wall_s"]
    rows += [f"{steps},{rate},{10 * rate},{rate},{EPISODES},{eval_s},{offline + (i + 1) * eval_s + i * online / 2}" for i, steps in enumerate(MEDIUM.eval_points())]
    (folder / "eval.csv").write_text("\n".join(rows) + "\n")
    (folder / "spec.json").write_text(json.dumps(spec.to_dict()))
    (folder / "status.json").write_text(json.dumps({"state": "done"}))
    (folder / "summary.json").write_text(json.dumps({"final_success_once": rate, "wall_s": offline + online + 3 * eval_s}))


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    root = tmp_path_factory.mktemp("records")
    for method, (mean, between) in TRUTH.items():
        for seed, successes in enumerate(_expected_counts(mean, between, 200)):
            _write_run(root, method, seed, successes)
    return root


def _simulated_power(seeds: int, episodes: int, effect_means: tuple[float, float], sims: int = 4000) -> float:
    """Welch's two-sided test at 0.05 on `sims` simulated experiments of the TRUE models."""
    rng = np.random.default_rng(7)
    rates = []
    for (_, between), mean in zip((TRUTH["e2dt"], TRUTH["dt"]), effect_means, strict=True):
        true = rng.beta(*_beta(mean, between), size=(sims, seeds))
        rates.append(rng.binomial(episodes, true) / episodes)
    return float((stats.ttest_ind(rates[0], rates[1], axis=1, equal_var=False).pvalue < 0.05).mean())


def test_the_records_give_back_the_known_variances_and_run_profile(records):
    found = arm_records([records], "medium", ["dt", "e2dt"], ["nut_assembly"], PROTOCOLS)
    for method, (mean, between) in TRUTH.items():
        model = arm(method, "nut_assembly", found[(method, "nut_assembly")], "medium").model
        assert model.seeds == 200 and model.mean == pytest.approx(mean, abs=0.005)
        assert model.between == pytest.approx(between, rel=0.15)
        profile = run_profile(found[(method, "nut_assembly")].profile_runs)
        assert (profile.offline_s, profile.online_s, profile.eval_s_per_episode) == pytest.approx(PROFILE[method])
        assert profile.wall_s(MEDIUM, 100) == pytest.approx(sum(PROFILE[method][:2]) + (2 * 20 + 100) * PROFILE[method][2])


def test_the_cheapest_design_reaches_80_percent_power_in_simulation(records):
    found = arm_records([records], "medium", ["dt", "e2dt"], ["nut_assembly"], PROTOCOLS)
    models = {m: arm(m, "nut_assembly", found[(m, "nut_assembly")], "medium").model for m in TRUTH}
    comparison = Comparison("nut_assembly", "e2dt", "dt", models["e2dt"], models["dt"])
    profiles = {m: run_profile(found[(m, "nut_assembly")].profile_runs) for m in TRUTH}
    effect = TRUTH["e2dt"][0] - TRUTH["dt"][0]
    table = designs([comparison], effect, MEDIUM.eval_episodes, lambda n, m: makespan([p.wall_s(MEDIUM, m) for p in profiles.values() for _ in range(n)], 2))
    best = cheapest(table)
    assert 3 <= best.seeds <= 20 and best.episodes > EPISODES  # an interior design: more episodes pay here
    assert all(best.wall_s <= d.wall_s for d in table)
    simulated = _simulated_power(best.seeds, best.episodes, (TRUTH["e2dt"][0], TRUTH["dt"][0]))
    assert simulated == pytest.approx(0.8, abs=0.05)
    assert simulated == pytest.approx(best.power, abs=0.03)  # the plan's own power of its design


def test_makespan_puts_the_longest_runs_first():
    assert makespan([2, 3, 4, 3], 2) == 6  # 4 + 2 | 3 + 3
    assert makespan([3, 3, 2, 2, 2], 2) == 7  # longest first is not always the best split (3 + 3 | 2 + 2 + 2 = 6): a bound within 4/3
    assert makespan([5, 1, 1], 3) == 5 and makespan([1.0] * 4, 1) == 4
    assert RunProfile(10, 20, 2.0, 1).wall_s(MEDIUM, 20) == 10 + 20 + 2.0 * 60


def test_an_arm_without_a_profile_borrows_one_and_says_from_where():
    dt_nut, dt_lift, e2dt_nut = RunProfile(100, 200, 3.0, 5), RunProfile(50, 150, 1.0, 2), RunProfile(120, 260, 4.0, 5)
    profiles = {("dt", "nut_assembly"): dt_nut, ("dt", "lift"): dt_lift, ("dt", "door_open"): None, ("e2dt", "nut_assembly"): e2dt_nut, ("e2dt", "door_open"): None, ("her", "nut_assembly"): None, ("her", "door_open"): None}
    filled = borrow_missing(profiles, {"nut_assembly": 300, "lift": 150, "door_open": 200})
    assert filled[("dt", "nut_assembly")] is dt_nut  # its own stays
    # the same method on the other tasks, evaluation seconds scaled by the horizons: 3.0 * 200/300, 1.0 * 200/150
    door = filled[("dt", "door_open")]
    assert (door.offline_s, door.online_s, door.eval_s_per_episode, door.runs) == pytest.approx((75, 175, (2.0 + 4 / 3) / 2, 7))
    assert door.borrowed == "dt on lift (horizon 150), nut_assembly (horizon 300), evaluation scaled to horizon 200"
    # no run of the method anywhere: the mean of the other methods on the same task
    her = filled[("her", "nut_assembly")]
    assert (her.offline_s, her.online_s, her.eval_s_per_episode) == pytest.approx((110, 230, 3.5)) and her.borrowed == "the mean of dt, e2dt on nut_assembly"
    # neither: the mean of every arm with its own profile (borrowed ones are not lent on), scaled: 3.0 * 2/3, 1.0 * 4/3, 4.0 * 2/3
    anywhere = filled[("her", "door_open")]
    assert anywhere.eval_s_per_episode == pytest.approx((2.0 + 4 / 3 + 8 / 3) / 3) and anywhere.offline_s == pytest.approx(90)
    assert anywhere.borrowed == "the mean of every arm with a profile, evaluation scaled to horizon 200"
    assert borrow_missing({("dt", "lift"): None}, {"lift": 150}) == {("dt", "lift"): None}  # no profile anywhere: unknown


def test_without_records_the_plan_states_its_prior_and_leaves_the_wall_time_unknown(tmp_path):
    found = arm_records([tmp_path], "medium", ["dt", "e2dt"], ["nut_assembly"], PROTOCOLS)
    said = arm("dt", "nut_assembly", found[("dt", "nut_assembly")], "medium")
    assert said.model == PRIOR and said.said.startswith("prior (no finished runs at medium): mean 50%, between-seed sd 10 points")
    table = designs([Comparison("nut_assembly", "e2dt", "dt", PRIOR, PRIOR)], 0.15, 20, lambda n, m: math.nan)
    best = cheapest(table)
    assert best == min(table, key=lambda d: (d.seeds, d.episodes)) and math.isnan(best.wall_s)


def test_the_command_prints_the_design_and_its_wall_time(records, capsys):
    main(["plan", "--method", "dt,e2dt", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--workers", "2", "--records", str(records)])
    out = capsys.readouterr().out
    assert "  e2dt on nut_assembly: mean 39.9%, between-seed sd 7.8 points, 200 seeds x 20 final episodes, from " in out  # truth: 40%, 8 points
    assert "dt on nut_assembly: offline 100 s, online 200 s, evaluation 1.0 s an episode (200 runs)" in out
    line = next(line for line in out.splitlines() if line.startswith("cheapest: "))
    assert line == "cheapest: 6 seeds x 120 final-evaluation episodes a run (12 runs), about 51 min with 2 worker(s)"
    assert "<- cheapest" in out and "final_eval_episodes: " in out
    # --seeds N prices a given design: N seeds x medium's 100 final episodes
    main(["plan", "--method", "dt,e2dt", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--seeds", "3", "--records", str(records)])
    line = capsys.readouterr().out.splitlines()[-1]
    found = arm_records([records], "medium", ["dt", "e2dt"], ["nut_assembly"], PROTOCOLS)
    models = {m: arm(m, "nut_assembly", found[(m, "nut_assembly")], "medium").model for m in ("dt", "e2dt")}
    power = design_power(0.15, models["e2dt"], models["dt"], 3, 100)
    wall = makespan([sum(PROFILE[m][:2]) + (2 * 20 + 100) * PROFILE[m][2] for m in ("dt", "e2dt") for _ in range(3)], 2)
    assert line == f"--seeds 3: 3 seeds x 100 final-evaluation episodes (medium's) a run: power {100 * power:.0f}% for the weakest comparison, 6 runs, about {format_duration(wall)} with 2 worker(s)"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--method", "dt,nope"], "unknown method 'nope' (valid: "),
        (["--task", "nut_assembli"], "unknown task 'nut_assembli' (valid: "),
        (["--budget", "huge"], "unknown budget 'huge' (valid: credibility, medium, medium_long, paper, quick, smoke)"),
        (["--effect", "1.5"], "--effect 1.5: give the difference in success rate to detect as a fraction in (0, 1)"),
        (["--method", "dt"], "--method dt: give at least two methods"),
        (["--seeds", "1"], "--seeds 1: give a number of seeds from 2"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message, capsys, tmp_path):
    given = dict(zip(args[::2], args[1::2], strict=True))
    options = {"--method": "dt,e2dt", "--task": "nut_assembly", "--budget": "medium", "--effect": "0.15"} | given
    with pytest.raises(SystemExit) as exited:
        main(["plan", *[x for pair in options.items() for x in pair], "--records", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert exited.value.code == 2 and err.startswith("error: ") and message in err and "\n" not in err


def _timed_run(root, method: str, seed: int, started: str, finished: str, scale: float, boot: str = "") -> None:
    """A finished run as _write_run writes it, its profile PROFILE[method] times `scale`, with its
    start and end in status.json (and the boot id of its machine, when given)."""
    _write_run(root, method, seed, 5)
    folder = root / RunSpec(method, "nut_assembly", seed, "medium").run_id
    offline, online, per_episode = (scale * v for v in PROFILE[method])
    rows = (folder / "eval.csv").read_text().splitlines()
    body = []
    for i, row in enumerate(rows[1:]):
        cells = row.split(",")
        cells[-2], cells[-1] = str(per_episode * EPISODES), str(offline + (i + 1) * per_episode * EPISODES + i * online / 2)
        body.append(",".join(cells))
    (folder / "eval.csv").write_text("\n".join(rows[:1] + body) + "\n")
    (folder / "summary.json").write_text(json.dumps({"final_success_once": 0.25, "wall_s": offline + online + 3 * per_episode * EPISODES}))
    status = {"state": "done", "started_at": started, "finished_at": finished} | ({"segments": [{"boot": boot}]} if boot else {})
    (folder / "status.json").write_text(json.dumps(status))


def test_the_backtest_predicts_each_run_from_the_runs_finished_before_it_started(tmp_path, capsys):
    """dt seed 0 (profile x1) ends before seed 1 (x2) starts; seed 2 (x3) starts after both; e2dt
    seed 0 starts after dt seed 0 ended, before any e2dt run: it borrows dt's. One machine (one
    day, no boot id): speed 1, the plain means."""
    _timed_run(tmp_path, "dt", 0, "2026-12-21T10:00:00+00:00", "2026-12-21T10:10:00+00:00", 1.0)
    _timed_run(tmp_path, "dt", 1, "2026-12-21T10:20:00+00:00", "2026-12-21T10:40:00+00:00", 2.0)
    _timed_run(tmp_path, "dt", 2, "2026-12-21T10:45:00+00:00", "2026-12-21T11:30:00+00:00", 3.0)
    _timed_run(tmp_path, "e2dt", 0, "2026-12-21T10:15:00+00:00", "2026-12-21T10:50:00+00:00", 1.0)
    main(["plan", "--method", "dt,e2dt", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--records", str(tmp_path), "--backtest"])
    out = capsys.readouterr().out.splitlines()
    rows = out[out.index(next(line for line in out if line.startswith("backtest: "))) + 2 :]
    wall = {m: sum(PROFILE[m][:2]) + 3 * EPISODES * PROFILE[m][2] for m in PROFILE}  # at scale 1, 20 final episodes
    expected = [  # (run, predicted, measured, basis): in the order they started
        ("e2dt on nut_assembly, seed 0", wall["dt"], wall["e2dt"], "1 run(s) borrowed"),
        ("dt on nut_assembly, seed 1", wall["dt"], 2 * wall["dt"], "1 run(s) of its own"),
        ("dt on nut_assembly, seed 2", 1.5 * wall["dt"], 3 * wall["dt"], "2 run(s) of its own"),
    ]
    assert len(rows) == len(expected) + 2
    for line, (run, predicted, measured, basis) in zip(rows, expected, strict=False):
        assert line.startswith(f"  {run}") and line.endswith(f"{measured / predicted:5.2f}  {basis}")
        assert f"   1.00  {format_duration(predicted):>9}  {format_duration(measured):>8}  " in line
    total_predicted, total_measured = sum(e[1] for e in expected), sum(e[2] for e in expected)
    assert rows[-2] == f"  without machine speeds (the mean profiles as recorded): predicted {format_duration(total_predicted)}, measured / predicted {total_measured / total_predicted:.2f}"
    assert rows[-1] == f"  total over 3 runs: predicted {format_duration(total_predicted)}, measured {format_duration(total_measured)}, measured / predicted {total_measured / total_predicted:.2f}"
    assert "machine speed: the records' runs are of one machine (day 2026-12-21, 4 runs): wall times at its speed" in out


def _speed_run(method: str, seed: int, machine: str, hour: int, scale: float, task: str = "nut_assembly"):
    """A PlanRun with PROFILE[method] x `scale`, 20 final episodes, on `machine` (a boot id)."""
    from pathlib import Path

    from harness.plan.records import PlanRun

    offline, online, per_episode = (scale * v for v in PROFILE[method])
    wall = offline + online + per_episode * 3 * EPISODES
    started, finished = f"2026-12-21T{hour:02d}:00", f"2026-12-21T{hour:02d}:30"
    return PlanRun(method, task, seed, Path("records"), 0.2, EPISODES, offline, online, per_episode, wall, started, finished, machine)


def test_machine_speeds_are_the_known_factors_of_two_machines():
    """Known answer: dt and e2dt run on machine a at their profiles and on machine b at half of
    them (with a spread of +-10 % per run about it, the same on both arms); b's speed is 0.5 and
    each arm's profile at speed 1 its truth; machine c, sharing no arm, takes b's speed; the plan
    prices at this machine's speed where it has runs, else at the latest runs' machine's."""
    from dataclasses import replace

    from harness.plan.machine_speed import fit_speeds

    runs = []
    for i, method in enumerate(("dt", "e2dt")):
        runs += [_speed_run(method, 0, "a", 1 + i, 1.0), _speed_run(method, 1, "a", 3 + i, 1.0)]
        runs += [_speed_run(method, 2, "b", 5 + i, 0.5 * 1.1), _speed_run(method, 3, "b", 7 + i, 0.5 / 1.1)]
    runs.append(_speed_run("dt", 0, "c", 9, 0.3, task="lift"))
    budgets = {"nut_assembly": MEDIUM, "lift": MEDIUM}
    speeds = fit_speeds(runs, budgets)
    assert speeds.speed["boot a"] == pytest.approx(1.0) and speeds.speed["boot b"] == pytest.approx(0.5)
    assert speeds.speed["boot c"] == pytest.approx(0.5) and speeds.latest == "boot c"
    for method in ("dt", "e2dt"):
        p = speeds.profiles[(method, "nut_assembly")]
        # the parts' mean over a's two runs (1, 1) and b's two divided by 0.5 (1.1, 1/1.1)
        assert (p.offline_s, p.online_s, p.eval_s_per_episode) == pytest.approx(tuple(v * (2 + 1.1 + 1 / 1.1) / 4 for v in PROFILE[method]))
    assert speeds.current(boot="b") == ("boot b", pytest.approx(0.5))
    assert speeds.current(boot="elsewhere") == ("boot c", pytest.approx(0.5))
    untimed = [_speed_run("dt", 0, "a", 1, 1.0)]
    untimed[0] = replace(untimed[0], wall_s=math.nan)  # no wall, so no profile to fit: speed 1, no machine
    assert fit_speeds(untimed, budgets).speed == {} and fit_speeds([], budgets).of("boot a") == 1.0


def test_the_plans_wall_time_runs_at_the_machines_speed(tmp_path, capsys):
    """The same arms on two machines (boot ids), the second running every run at twice the first's
    wall: a plan priced on the first (this boot) costs half what it costs on the second (the
    latest runs' machine, when this one made none); the profiles printed are at that speed."""
    from harness.plan.machine_speed import this_boot

    here = this_boot() or "this-boot"
    for seed, method in enumerate(("dt", "e2dt") * 2):
        _timed_run(tmp_path, method, seed, f"2026-12-21T{10 + seed:02d}:00:00+00:00", f"2026-12-21T{10 + seed:02d}:30:00+00:00", 1.0, boot=here)
        _timed_run(tmp_path, method, seed + 10, f"2026-12-22T{10 + seed:02d}:00:00+00:00", f"2026-12-22T{10 + seed:02d}:30:00+00:00", 2.0, boot="another")
    main(["plan", "--method", "dt,e2dt", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--seeds", "3", "--workers", "1", "--records", str(tmp_path)])
    out = capsys.readouterr().out.splitlines()
    unit = {m: sum(PROFILE[m][:2]) + 140 * PROFILE[m][2] for m in PROFILE}  # medium: 2 x 20 + 100 episodes
    factor = 1.0 if this_boot() else 2.0  # without a boot id the plan cannot know it is on the first
    assert out[-1].endswith(f"6 runs, about {format_duration(factor * 3 * (unit['dt'] + unit['e2dt']))} with 1 worker(s)")
    offline, online, per_episode = (factor * v for v in PROFILE["dt"])
    assert f"  dt on nut_assembly: offline {format_duration(offline)}, online {format_duration(online)}, evaluation {per_episode:.1f} s an episode (4 runs)" in out
    speed = next(line for line in out if line.startswith("machine speed: "))
    assert (f"this machine's speed (boot {here})" if this_boot() else "the speed of the latest runs' machine (boot another;") in speed
    assert "boot another 2.00 (4 runs)" in speed


def test_a_set_variant_is_an_arm_of_its_own_and_borrows_its_methods_profile(tmp_path, capsys):
    """e2dt[is_exponent=0.5] (typed with .5: normalised to the report's row name) reads only the
    runs recorded with that --set; with none of its own it is priced by e2dt's profile on the same
    task, and the design's commands give it its own `harness run ... --set`."""
    for seed, successes in enumerate(_expected_counts(*TRUTH["dt"], 6)):
        _write_run(tmp_path, "dt", seed, successes)
    for seed in range(3):
        _write_run(tmp_path, "e2dt", seed, 8)
    for seed, rate in enumerate((1.0, 0.9)):  # two runs of the variant, without a run profile
        variant = RunSpec("e2dt", "nut_assembly", seed, "medium", (("is_exponent", 0.5),))
        (tmp_path / variant.run_id).mkdir(parents=True)
        (tmp_path / variant.run_id / "spec.json").write_text(json.dumps(variant.to_dict()))
        (tmp_path / variant.run_id / "status.json").write_text(json.dumps({"state": "done"}))
        (tmp_path / variant.run_id / "summary.json").write_text(json.dumps({"final_success_once": rate}))
        (tmp_path / variant.run_id / "eval.csv").write_text(f"env_steps,success_once,episodes\n6000,{rate},20\n")
    main(["plan", "--method", "dt,e2dt,e2dt[is_exponent=.5]", "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--records", str(tmp_path)])
    out = capsys.readouterr().out
    assert "  e2dt on nut_assembly: mean 40.0%" in out
    assert "  e2dt[is_exponent=0.5] on nut_assembly: mean 95.0%" in out  # its own runs only
    offline, online, per_episode = PROFILE["e2dt"]
    assert f"  e2dt[is_exponent=0.5] on nut_assembly: offline {format_duration(offline)}, online {format_duration(online)}, evaluation {per_episode:.1f} s an episode (3 runs; borrowed: none of its own, from e2dt on nut_assembly, its method without --set)" in out
    line = next(row for row in out.splitlines() if row.startswith("to run it: "))
    assert line.endswith("--workers 2")
    assert "then harness run --method dt,e2dt --task nut_assembly --budget medium --seeds 0-" in line
    assert "; harness run --method e2dt --task nut_assembly --budget medium --seeds 0-" in line and " --set is_exponent=0.5 --workers 2" in line


def test_a_variant_names_commas_inside_its_brackets_and_a_bad_key_is_one_line(capsys, tmp_path):
    from harness.plan.cli import _names

    assert _names("dt, e2dt[H=20,eta=0.7],relo", "--method") == ["dt", "e2dt[H=20,eta=0.7]", "relo"]
    for method, message in (("dt,e2dt[nope=1]", "--set nope: unknown key for method 'e2dt'"), ("dt,e2dt[]", "a variant is method[key=value,...]")):
        with pytest.raises(SystemExit) as exited:
            main(["plan", "--method", method, "--task", "nut_assembly", "--budget", "medium", "--effect", "0.15", "--records", str(tmp_path)])
        err = capsys.readouterr().err.strip()
        assert exited.value.code == 2 and message in err and "\n" not in err, err


def test_the_reference_readme_backtest_is_what_the_command_prints_on_its_records(capsys, monkeypatch):
    """reports/reference/README.md, "Plan against measured": its block is `harness plan --backtest`'s
    output on reports/reference/records (fails when a run is added there and the block is not)."""
    from pathlib import Path

    repo = Path(__file__).resolve().parent.parent
    monkeypatch.chdir(repo)
    lines = (repo / "reports/reference/README.md").read_text(encoding="utf-8").splitlines()
    start = lines.index(next(line for line in lines if line.startswith("    backtest: ")))
    end = next(i for i in range(start, len(lines)) if lines[i].startswith("      total over "))
    block = [line[4:] for line in lines[start : end + 1]]
    tasks = "nut_assembly,block_stack,door_open,pick_place"
    main(["plan", "--method", "dt,e2dt,e2dt[is_exponent=0.5],e2dt-quality-only,e2dt-diversity-only,relo,her", "--task", tasks, "--budget", "medium", "--effect", "0.15", "--workers", "2", "--records", "reports/reference/records", "--backtest"])
    out = capsys.readouterr().out.splitlines()
    assert out[out.index(block[0]) :] == block
