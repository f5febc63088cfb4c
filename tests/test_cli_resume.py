"""Through the CLI, in separate processes: a real `kill -9` of a `bc`, `dt` or `e2dt` run resumes
to exactly the records of an uninterrupted run (eval.csv, train.csv, selection.csv; timing
columns aside), and two processes with different hash seeds write the same records."""

import json

import pandas as pd
import pytest

from tests.crash_helpers import killable_harness

METHODS = ("bc", "dt", "e2dt")
TIMINGS = ("wall_s", "eval_wall_s", "embed_s", "uncertainty_s", "quality_s", "dpp_s", "refresh_s")
ONE_THREAD = {"HARNESS_TORCH_THREADS": "1", "HARNESS_CHECKPOINT_EVERY_S": "0"}


def _args(methods, results, data):
    return ("run", "--method", methods, "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--workers", "1", "--results", str(results), "--data-dir", str(data))


def _folder(results, method):
    return results / "smoke" / "toy_reach" / method / "default" / "seed0"


def _records(folder):
    out = {}
    for name in ("eval", "train", "selection"):
        if (folder / f"{name}.csv").exists():
            frame = pd.read_csv(folder / f"{name}.csv", keep_default_na=False)
            out[name] = frame.drop(columns=[c for c in TIMINGS if c in frame])
    return out


def _assert_same_records(expected_folder, got_folder):
    expected, got = _records(expected_folder), _records(got_folder)
    assert expected.keys() == got.keys() and "eval" in expected and "train" in expected
    for name in expected:
        pd.testing.assert_frame_equal(expected[name], got[name], obj=f"{got_folder} {name}.csv")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Uninterrupted runs of every method (one process, PYTHONHASHSEED=0), and the shared data folder."""
    root = tmp_path_factory.mktemp("cli_resume")
    results, data = root / "reference", root / "data"
    proc = killable_harness(*_args(",".join(METHODS), results, data), env=ONE_THREAD | {"PYTHONHASHSEED": "0"})
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return results, data


@pytest.mark.parametrize("method", METHODS)
def test_kill_9_after_an_evaluation_resumes_to_the_records_of_an_uninterrupted_run(method, reference, tmp_path):
    ref_results, data = reference
    results = tmp_path / "results"
    folder = _folder(results, method)
    # killed right after the evaluation at env step 40 wrote its row, before the checkpoint after it
    killed = killable_harness(*_args(method, results, data), kill="evaluation:2", env=ONE_THREAD | {"PYTHONHASHSEED": "1"})
    assert killed.returncode == -9, killed.stderr + killed.stdout
    assert json.loads((folder / "status.json").read_text())["state"] == "running"  # a kill -9 leaves no word
    assert not (folder / "summary.json").exists()
    assert list(pd.read_csv(folder / "eval.csv")["env_steps"]) == [0, 40]
    resumed = killable_harness(*_args(method, results, data), env=ONE_THREAD | {"PYTHONHASHSEED": "2"})
    assert resumed.returncode == 0, resumed.stderr + resumed.stdout
    status = json.loads((folder / "status.json").read_text())
    assert status["state"] == "done" and len(status["resumed_at"]) == 1
    _assert_same_records(_folder(ref_results, method), folder)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["final_success_once"] == pd.read_csv(folder / "eval.csv")["success_once"].iloc[-1]


def test_two_processes_with_different_hash_seeds_write_the_same_records(reference, tmp_path):
    ref_results, data = reference
    again = killable_harness(*_args("e2dt", tmp_path / "again", data), env=ONE_THREAD | {"PYTHONHASHSEED": "12345"})
    assert again.returncode == 0, again.stderr + again.stdout
    _assert_same_records(_folder(ref_results, "e2dt"), _folder(tmp_path / "again", "e2dt"))
    ref_summary = json.loads((_folder(ref_results, "e2dt") / "summary.json").read_text())
    summary = json.loads((_folder(tmp_path / "again", "e2dt") / "summary.json").read_text())
    assert {k: v for k, v in summary.items() if k != "wall_s"} == {k: v for k, v in ref_summary.items() if k != "wall_s"}


def test_deterministic_mode_run_again_gives_the_same_records(reference, tmp_path):
    """`--deterministic` (the CPU default, given explicitly here): a second process writes the
    reference run's records exactly, and the run says it ran deterministic on the CPU."""
    ref_results, data = reference
    again = killable_harness(*_args("e2dt", tmp_path / "det", data), "--deterministic", env=ONE_THREAD | {"PYTHONHASHSEED": "7"})
    assert again.returncode == 0, again.stderr + again.stdout
    assert again.stdout.splitlines()[0] == "device: cpu, deterministic, 1 torch thread(s) per job, sim backend cpu"
    for results in (ref_results, tmp_path / "det"):
        config = json.loads((_folder(results, "e2dt") / "config.json").read_text())
        assert (config["device"], config["deterministic"]) == ("cpu", True)
    _assert_same_records(_folder(ref_results, "e2dt"), _folder(tmp_path / "det", "e2dt"))


def _auto_device(args):
    args = list(args)
    args[args.index("--device") + 1] = "auto"
    return args


def test_a_resume_on_another_device_is_refused_in_one_line_unless_allowed(reference, tmp_path):
    """A run recorded on a CUDA node (its segment in status.json says cuda) and resumed with
    `--device auto` where no GPU is: refused, one line, exit 2, nothing written, both before
    the launch (the CLI) and under the run's lock (the runner, what Slurm and Ray jobs hit);
    with --allow-device-change it resumes and keeps both segments."""
    from harness.errors import UserError
    from harness.protocol.spec import RunSpec
    from harness.runner import run_one

    _, data = reference
    results = tmp_path / "results"
    folder = _folder(results, "bc")
    killed = killable_harness(*_args("bc", results, data), kill="evaluation:2", env=ONE_THREAD)
    assert killed.returncode == -9, killed.stderr + killed.stdout
    status = json.loads((folder / "status.json").read_text())
    assert [s["device"] for s in status["segments"]] == ["cpu"]
    status["segments"][0] |= {"device": "cuda", "gpu": "NVIDIA H100 80GB HBM3"}  # as a CUDA node records it
    (folder / "status.json").write_text(json.dumps(status))
    before = {name: (folder / name).read_bytes() for name in ("status.json", "config.json", "eval.csv", "log.txt")}

    refused = killable_harness(*_auto_device(_args("bc", results, data)), env=ONE_THREAD)
    lines = [line for line in refused.stderr.splitlines() if line.strip()]
    assert refused.returncode == 2 and len(lines) == 1, refused.stderr + refused.stdout
    assert "recorded on cuda (sim backend cpu) and would resume on cpu" in lines[0] and "--allow-device-change" in lines[0]
    with pytest.raises(UserError, match="recorded on cuda"):
        run_one(RunSpec("bc", "toy_reach", 0, "smoke"), results, data, device="cpu", show_progress=False)
    assert {name: (folder / name).read_bytes() for name in before} == before

    allowed = killable_harness(*_auto_device(_args("bc", results, data)), "--allow-device-change", env=ONE_THREAD)
    assert allowed.returncode == 0, allowed.stderr + allowed.stdout
    status = json.loads((folder / "status.json").read_text())
    assert status["state"] == "done" and [s["device"] for s in status["segments"]] == ["cuda", "cpu"]
    assert "device change allowed (--allow-device-change): device 'cuda' -> 'cpu'" in (folder / "log.txt").read_text()
    assert json.loads((folder / "config.json").read_text())["device"] == "cuda"  # the device the run started on
