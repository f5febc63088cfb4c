"""Every DT-family method runs end to end with the smoke budget (toy task; and, once the
robosuite tasks are registered, `lift` through the CLI)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from harness.errors import UserError
from harness.protocol.spec import RunSpec
from harness.runner import run_one
from methods.dt.sampling.selection_record import SELECTION_COLUMNS
from methods.dt.training import TRAIN_COLUMNS

DT_METHODS = ("dt", "e2dt", "e2dt-quality-only", "e2dt-diversity-only", "relo")
SAMPLER_OF = {"dt": "uniform", "e2dt": "e2dt", "e2dt-quality-only": "quality_only", "e2dt-diversity-only": "diversity_only", "relo": "relo"}


@pytest.fixture(autouse=True)
def _one_torch_thread(monkeypatch):
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


@pytest.fixture(scope="module")
def toy_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("dt_family")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("HARNESS_TORCH_THREADS", "1")
        outcomes = {m: run_one(RunSpec(m, "toy_reach", 0, "smoke"), root / "results", root / "data", device="cpu", show_progress=False) for m in DT_METHODS}
    outcomes["data_dir"] = root / "data"
    return outcomes


@pytest.mark.parametrize("method", DT_METHODS)
def test_each_method_runs_the_smoke_protocol_on_the_toy_task(toy_runs, method):
    outcome = toy_runs[method]
    assert outcome.state == "done"
    evals = pd.read_csv(outcome.folder / "eval.csv")
    assert list(evals["env_steps"]) == [0, 40, 80]
    train = pd.read_csv(outcome.folder / "train.csv")
    assert tuple(c for c in train.columns if c not in ("env_steps", "wall_s")) == TRAIN_COLUMNS
    assert list(train["phase"]) == ["offline", "offline", "online", "online"]
    assert train["online_updates"].iloc[-1] == 80 and train["updates"].iloc[-1] == 100
    assert train["loss"].notna().all()
    selection = pd.read_csv(outcome.folder / "selection.csv", keep_default_na=False)
    assert tuple(c for c in selection.columns if c not in ("env_steps", "wall_s")) == SELECTION_COLUMNS
    assert set(selection["sampler"]) == {SAMPLER_OF[method]}
    assert list(selection["update"]) == [0, 20, 40, 60]  # K = 20 at the smoke budget, 80 online updates
    config = json.loads((outcome.folder / "config.json").read_text())["config"]
    assert config["H"] == 5 and config["K"] == 20


def test_the_ablations_share_e2dt_config_and_the_offline_phase(toy_runs):
    configs = {m: json.loads((toy_runs[m].folder / "config.json").read_text())["config"] for m in DT_METHODS}
    assert configs["e2dt"] == configs["e2dt-quality-only"] == configs["e2dt-diversity-only"]
    # the offline phase is uniform for every method: identical pretraining records
    offline = [pd.read_csv(toy_runs[m].folder / "train.csv").query("phase == 'offline'").drop(columns=["wall_s"]) for m in DT_METHODS]
    for other in offline[1:]:
        pd.testing.assert_frame_equal(offline[0].reset_index(drop=True), other.reset_index(drop=True))


def test_same_seed_same_records(tmp_path, toy_runs):
    again = run_one(RunSpec("e2dt", "toy_reach", 0, "smoke"), tmp_path / "again", toy_runs["data_dir"], device="cpu", show_progress=False)
    for name in ("eval", "train", "selection"):
        drop = ("wall_s", "eval_wall_s", "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s")
        a = pd.read_csv(toy_runs["e2dt"].folder / f"{name}.csv")
        b = pd.read_csv(again.folder / f"{name}.csv")
        pd.testing.assert_frame_equal(a.drop(columns=[c for c in drop if c in a]), b.drop(columns=[c for c in drop if c in b]))


def test_quality_weights_that_do_not_sum_to_one_fail_at_the_start(tmp_path):
    spec = RunSpec("e2dt", "toy_reach", 0, "smoke", (("alpha", 0.9),))
    with pytest.raises(UserError, match="alpha \\+ beta \\+ zeta must be 1"):
        run_one(spec, tmp_path / "r", tmp_path / "d", device="cpu", show_progress=False)


IN_CI = os.environ.get("CI") == "true"


def _lift_registered() -> bool:
    try:
        from harness.registry import task_names

        return "lift" in task_names()
    except Exception:  # noqa: BLE001 - robosuite not importable here
        return False


@pytest.mark.skipif(not IN_CI and not _lift_registered(), reason="the robosuite task `lift` cannot run here (in CI this test fails instead)")
def test_cli_runs_every_dt_method_on_lift_with_the_smoke_budget(tmp_path):
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, HARNESS_QUIET="1", HARNESS_TORCH_THREADS="1", PYTHONPATH=str(root))
    cmd = [sys.executable, "-m", "harness.cli", "run", "--method", ",".join(DT_METHODS), "--task", "lift", "--budget", "smoke",
           "--results", str(tmp_path / "results"), "--data-dir", str(tmp_path / "data"), "--device", "cpu"]  # fmt: skip
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900, cwd=root, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stdout + done.stderr
    for method in DT_METHODS:
        folder = tmp_path / "results" / "smoke" / "lift" / method / "default" / "seed0"
        assert json.loads((folder / "status.json").read_text())["state"] == "done", method
        assert list(pd.read_csv(folder / "eval.csv")["env_steps"]) == [0, 40, 80], method
        assert set(pd.read_csv(folder / "selection.csv")["sampler"]) == {SAMPLER_OF[method]}
