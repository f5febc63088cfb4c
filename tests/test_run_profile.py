"""`harness run --profile` and `--eval-workers`: the profile adds up to the run's wall time and
names its parts; eval workers and profiling change how fast the records are made, never the
records; a grid keeps eval workers × concurrent jobs within the cores unless told otherwise."""

from __future__ import annotations

import json

import pandas as pd
import pytest

import tests.toy_task  # noqa: F401  (registers toy_reach)
from harness.launch.eval_workers import cores_per_job, eval_workers_per_job
from harness.protocol.spec import RunSpec
from harness.run_profile import SECTIONS, RunProfile, profiling, section
from harness.runner import PROFILE_FILE, run_one
from tests.cli_helpers import harness

TIME_COLUMNS = ("wall_s", "eval_wall_s", "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s")


def test_nested_sections_count_exclusive_time_and_add_up():
    with profiling() as profile:
        with section("eval_other"):
            with section("eval_env"):
                pass
            profile.add("eval_policy", 0.5)
        with section("records"):
            pass
    assert isinstance(profile, RunProfile)
    data = profile.to_dict(wall_s=10.0)
    seconds = {row["key"]: row["seconds"] for row in data["sections"]}
    assert seconds["eval_policy"] == 0.5 and seconds["eval_other"] < 0.01  # the 0.5 s is taken out of its parent
    assert sum(seconds.values()) == pytest.approx(10.0, abs=0.002)
    assert [row["key"] for row in data["sections"]] == [*SECTIONS, "other"]
    assert section("records").__class__.__name__ == "nullcontext"  # no profile active: a no-op


def _records(folder) -> dict[str, pd.DataFrame]:
    return {name: pd.read_csv(folder / f"{name}.csv").drop(columns=list(TIME_COLUMNS), errors="ignore") for name in ("eval", "train", "selection")}


def test_a_profiled_run_with_eval_workers_writes_the_same_records(tmp_path):
    spec = RunSpec("e2dt", "toy_reach", 0, "smoke")
    plain = run_one(spec, tmp_path / "plain", tmp_path / "data", device="cpu", show_progress=False)
    profiled = run_one(spec, tmp_path / "profiled", tmp_path / "data", device="cpu", show_progress=False, eval_workers=2, profile=True)
    assert not (plain.folder / PROFILE_FILE).exists()
    for name, frame in _records(plain.folder).items():
        pd.testing.assert_frame_equal(frame, _records(profiled.folder)[name], check_exact=True, obj=name)
    data = json.loads((profiled.folder / PROFILE_FILE).read_text())
    rows = {row["key"]: row for row in data["sections"]}
    assert data["eval_workers"] == 2 and data["run_id"] == spec.run_id and data["resumed"] is False
    assert sum(row["seconds"] for row in rows.values()) == pytest.approx(data["wall_s"], abs=0.02)
    assert rows["offline_updates"]["calls"] == 20 and rows["online_acting"]["calls"] == 80
    assert rows["online_env"]["calls"] == 80 + 2  # the steps and the resets of the 2 training episodes
    assert rows["eval_env"]["calls"] == rows["eval_policy"]["calls"] == 3 * 40  # 3 evaluations of 40 batched steps (smoke horizon)
    assert rows["sampler_kdpp"]["calls"] > 0 and rows["checkpoints"]["calls"] > 0 and rows["records"]["calls"] > 0


def test_the_cli_prints_the_profile_table(tmp_path):
    result = harness(
        "run", "--method", "bc", "--task", "toy_reach", "--budget", "smoke", "--results", str(tmp_path / "r"), "--data-dir", str(tmp_path / "d"),
        "--profile", "--eval-workers", "auto", env={"HARNESS_IMPORTS": "tests.toy_task", "COLUMNS": "200"},
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "run profile of smoke/toy_reach/bc/default/seed0" in result.stdout
    for label in ("offline-log loading", "evaluation: simulator (step, reset)", "evaluation: policy acting", "total"):
        assert label in result.stdout


def test_grid_eval_workers_stay_within_the_cores():
    assert cores_per_job("local", 16, 4) == 4 and cores_per_job("local", 2, 8) == 1 and cores_per_job("local", 2, 1) == 2
    assert cores_per_job("slurm", 64, 10, slurm_cpus=8) == 8 and cores_per_job("ray", 64, 10, ray_cpus=3.0) == 3
    assert eval_workers_per_job(None, 4) == (4, "")  # auto: the job's share
    assert eval_workers_per_job(2, 4) == (2, "")
    lowered, note = eval_workers_per_job(8, 4)
    assert lowered == 4 and "lowered to 4" in note and "--eval-oversubscribe" in note
    assert eval_workers_per_job(8, 4, oversubscribe=True) == (8, "")


def test_launch_jobs_passes_eval_workers_and_profile_to_the_run(tmp_path):
    from harness.launch import launch_jobs
    from harness.launch.grid import default_workers

    specs = [RunSpec("bc", "toy_reach", 0, "smoke")]
    requested = default_workers() + 1  # more than the cores: lowered to the job's share
    launch_jobs(specs, "local", None, tmp_path / "r", tmp_path / "d", "cpu", imports=["tests.toy_task"], show_progress=False, eval_workers=requested, profile=True)
    assert json.loads((tmp_path / "r" / specs[0].run_id / PROFILE_FILE).read_text())["eval_workers"] == default_workers()
