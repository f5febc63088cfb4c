"""The store and the offline logs under deliberate faults (issue 13, items 6-10): damaged
records, a kill while a dataset's checksum is written, temporaries a kill left, a second
process between the state check and the lock, and file modes on a shared cluster."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from harness import runner
from harness.errors import UserError
from harness.logs.cache import LogsSpec, load_or_make_logs
from harness.logs.robomimic_hdf5 import checksum_path, file_sha256, read_dataset
from harness.protocol.spec import RunSpec
from harness.records.simulator_log import route_mujoco_log
from harness.records.store import DONE, PARTIAL, RunStore
from harness.registry import get_task
from harness.runner import run_one
from tests.cli_helpers import harness, harness_in_process
from tests.crash_helpers import killed_after_evaluation

SPEC = RunSpec("bc", "toy_reach", 0, "smoke")
TOY = {"HARNESS_IMPORTS": "tests.toy_task"}


def _run(results, data_dir, **kw):
    return run_one(SPEC, results, data_dir, device="cpu", show_progress=False, **kw)


def _run_args(results, data_dir, *extra) -> list[str]:
    return ["run", "--method", "bc", "--task", "toy_reach", "--budget", "smoke", "--device", "cpu", "--results", str(results), "--data-dir", str(data_dir), *extra]


def _cli_run(results, data_dir, *extra):
    return harness(*_run_args(results, data_dir, *extra), env=TOY)


def _toy_logs_spec():
    task = get_task("toy_reach")
    return task, LogsSpec(task.name, 3, (("expert", 0.5), ("noisy", 0.5)), 0, 20)


def test_damaged_records_are_rebuilt_or_one_line_never_a_traceback(tmp_path, capsys):
    """Item 6: a status.json of binary garbage or a JSON list reads as unfinished (dry run) and
    the run rebuilds it; an empty .sha256 beside a user's dataset is one line, exit 2. (The dry
    runs and the refusal run in process: `harness_in_process`.)"""
    results, data = tmp_path / "results", tmp_path / "data"
    assert _cli_run(results, data).returncode == 0
    folder = RunStore(results).folder(SPEC)
    for garbage in (b"\xff\xfe\x00garbage\x80", b"[1, 2, 3]"):
        folder.status_file.write_bytes(garbage)
        dry = harness_in_process(capsys, *_run_args(results, data, "--dry-run"))
        assert dry.returncode == 0 and "Traceback" not in dry.stderr, dry.stderr
        assert "partial" in dry.stdout
        again = _cli_run(results, data)
        assert again.returncode == 0 and "Traceback" not in again.stderr, again.stderr
        assert folder.state() == DONE and json.loads(folder.status_file.read_text())["state"] == "done"

    dataset = next(data.rglob("*.hdf5"))
    user = tmp_path / "mine.hdf5"
    user.write_bytes(dataset.read_bytes())
    checksum_path(user).write_text("")
    other = tmp_path / "other"
    proc = harness_in_process(capsys, *_run_args(other, data, "--dataset", str(user)))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert f"{user}.sha256 holds no sha256" in lines[0]
    assert not other.exists()


def test_logs_never_appear_without_their_checksum_and_unchecked_logs_are_made_again(tmp_path, monkeypatch):
    """Item 7: the checksum is in place before the data file is; logs whose checksum is missing
    are made again (a flipped byte in them is never used); a user's file without one gets its
    sha256 computed and recorded."""
    task, spec = _toy_logs_spec()
    path = spec.path(tmp_path)
    original = load_or_make_logs(task, spec, tmp_path)
    assert original.sha256 == file_sha256(path)

    path.unlink()
    checksum_path(path).unlink()

    def killed_at_rename(self, target):
        raise KeyboardInterrupt("kill -9 just before the data file is renamed into place")

    with monkeypatch.context() as patch:
        patch.setattr(type(path), "replace", killed_at_rename)
        with pytest.raises(KeyboardInterrupt):
            load_or_make_logs(task, spec, tmp_path)
    assert checksum_path(path).exists() and not path.exists()  # a checksum without data, never the reverse

    load_or_make_logs(task, spec, tmp_path)
    checksum_path(path).unlink()  # what a kill at that moment left before this fix
    data = bytearray(path.read_bytes())
    data[-200:-136] = bytes(64)  # 64 bytes flipped in the last demo's arrays
    path.write_bytes(bytes(data))
    remade = load_or_make_logs(task, spec, tmp_path)
    assert remade.sha256 == original.sha256 == file_sha256(path)
    np.testing.assert_array_equal(remade.trajectories[-1].actions, original.trajectories[-1].actions)

    user = tmp_path / "user.hdf5"
    user.write_bytes(path.read_bytes())
    assert read_dataset(user).sha256 == original.sha256  # recorded, not ""


def test_mujoco_warnings_go_into_the_run_folder(tmp_path, monkeypatch):
    """Item 7's last part: MuJoCo's log is written into the run folder, not the working directory."""
    mujoco = pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    run_folder = tmp_path / "run"
    run_folder.mkdir()
    previous = mujoco.get_mju_user_warning()
    try:
        route_mujoco_log(run_folder)
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
        data = mujoco.MjData(model)
        data.qvel[:] = np.nan
        mujoco.mj_step(model, data)
    finally:
        mujoco.set_mju_user_warning(previous)
    assert "Nan, Inf or huge value" in (run_folder / "MUJOCO_LOG.TXT").read_text()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_temporaries_left_by_a_kill_are_removed_by_the_next_lock_holder(results_dir, data_dir, monkeypatch):
    """Item 8: `.last.pt.XXXX.tmp` in checkpoints/, `.status.json.XXXX.tmp` in the run folder and
    `.<logs>.hdf5.XXXX.tmp` in the data folder are removed once the lock is held."""
    with killed_after_evaluation(monkeypatch, 2):
        _run(results_dir, data_dir, checkpoint_every_s=0.0)
    folder = RunStore(results_dir).folder(SPEC)
    assert folder.state() == PARTIAL
    logs = next(data_dir.rglob("*.hdf5"))
    left = [folder.checkpoint_dir / ".last.pt.k1ll3d.tmp", folder.path / ".status.json.k1ll3d.tmp", logs.with_name(f".{logs.name}.k1ll3d.tmp")]
    keep = logs.with_name("unrelated.tmp")
    for path in left + [keep]:
        path.write_bytes(b"half written")
    assert _run(results_dir, data_dir).state == "done"
    assert [p for p in left if p.exists()] == []
    assert keep.exists()


def test_a_run_finished_by_another_process_between_check_and_lock_is_not_entered(results_dir, data_dir, monkeypatch):
    """Item 9: the state is read again under the lock; a run another process finished after
    this one's first check is skipped, its summary.json and status.json untouched."""
    real_load = runner.load_run_dataset
    other: dict[str, object] = {}

    def other_process_finishes_it_first(*args, **kwargs):
        if not other:
            monkeypatch.setattr(runner, "load_run_dataset", real_load)
            other["outcome"] = _run(results_dir, data_dir)  # the second process, between our check and our lock
            folder = RunStore(results_dir).folder(SPEC)
            other["files"] = {name: (folder.path / name).read_bytes() for name in ("summary.json", "status.json", "eval.csv")}
        return real_load(*args, **kwargs)

    monkeypatch.setattr(runner, "load_run_dataset", other_process_finishes_it_first)
    outcome = _run(results_dir, data_dir)
    assert other["outcome"].state == "done"
    assert outcome.state == "skipped" and outcome.reason == "already done"
    folder = RunStore(results_dir).folder(SPEC)
    assert {name: (folder.path / name).read_bytes() for name in other["files"]} == other["files"]


def test_records_and_logs_get_the_umask_mode_like_the_csvs(results_dir, data_dir):
    """Item 10: summary/spec/status/config JSON, checkpoints and the HDF5 are written with the
    umask's mode (0640 under umask 027), as the CSVs are, not mkstemp's 0600."""
    previous = os.umask(0o027)
    try:
        _run(results_dir, data_dir)
    finally:
        os.umask(previous)
    folder = RunStore(results_dir).folder(SPEC)
    files = [folder.path / n for n in ("summary.json", "spec.json", "status.json", "config.json", "eval.csv", "train.csv")]
    files += [folder.last_checkpoint, next(data_dir.rglob("*.hdf5")), next(data_dir.rglob("*.sha256"))]
    modes = {p.name: oct(stat.S_IMODE(p.stat().st_mode)) for p in files}
    assert set(modes.values()) == {oct(0o640)}, modes


def test_read_dataset_names_a_damaged_checksum(tmp_path):
    task, spec = _toy_logs_spec()
    load_or_make_logs(task, spec, tmp_path)
    path = spec.path(tmp_path)
    checksum_path(path).write_bytes(b"\x00\xff")
    with pytest.raises(UserError, match=r"holds no sha256 \(empty or damaged\)"):
        read_dataset(path)
    assert load_or_make_logs(task, spec, tmp_path).sha256 == file_sha256(path)  # the cache makes it again
