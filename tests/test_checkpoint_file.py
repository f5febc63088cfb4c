"""Checkpoints load as data, never as code (issue #30 item 8, harness/records/checkpoint_file.py):
a crafted checkpoint whose unpickling would run a shell command is refused in one line and
nothing of it runs; every type a method's bundle holds still loads exactly."""

from __future__ import annotations

import json
import os
import pickle
import random
from dataclasses import dataclass

import numpy as np
import pytest
import torch

from harness.dataset import Trajectory
from harness.errors import UserError
from harness.records import checkpoint_file
from harness.records.store import RunFolder, RunStore
from tests.test_store_faults import SPEC, _cli_run


class RunsShell:
    """Unpickling this calls os.system: what a crafted `last.pt` would hold."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@dataclass
class PluginState:
    steps: int
    weights: np.ndarray


def _crafted(path, marker, raw_pickle=False):
    bundle = {"harness": {"env_steps": 0}, "method": RunsShell(marker)}
    if raw_pickle:  # not even torch's zip format: a bare pickle stream
        path.write_bytes(pickle.dumps(bundle, protocol=2))
    else:
        torch.save(bundle, path)


@pytest.mark.parametrize("raw_pickle", [False, True], ids=["torch-zip", "bare-pickle"])
def test_a_checkpoint_that_would_run_code_is_refused_and_not_replaced_by_the_backup(tmp_path, raw_pickle):
    folder = RunFolder(tmp_path / "run")
    folder.save_checkpoint({"n": 1})
    folder.save_checkpoint({"n": 2})
    marker = tmp_path / "ran"
    _crafted(folder.last_checkpoint, marker, raw_pickle)
    with pytest.raises(UserError) as refused:
        folder.load_checkpoint()
    message = str(refused.value)
    assert "\n" not in message and str(folder.last_checkpoint) in message and "not loadable" in message
    assert "system" in message  # names what it would have called
    assert not marker.exists()


def test_harness_run_refuses_to_resume_from_a_crafted_checkpoint_with_exit_2(tmp_path):
    results, data = tmp_path / "results", tmp_path / "data"
    folder = RunStore(results).folder(SPEC)
    folder.path.mkdir(parents=True)
    folder.spec_file.write_text(json.dumps(SPEC.to_dict()))  # a partial run: its spec and a checkpoint
    folder.save_checkpoint({"n": 1})
    marker = tmp_path / "ran"
    _crafted(folder.last_checkpoint, marker)
    before = {p: p.read_bytes() for p in folder.path.rglob("*") if p.is_file()}
    result = _cli_run(results, data)
    assert result.returncode == 2, result.stderr + result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "last.pt is not loadable" in lines[0], result.stderr
    assert not marker.exists()
    assert {p: p.read_bytes() for p in folder.path.rglob("*") if p.is_file()} == before  # nothing rewritten, nothing wiped


def test_every_type_a_method_bundle_holds_loads_exactly_as_data(tmp_path):
    """What the 11 methods' bundles hold (read off real smoke checkpoints): tensors, the RNG
    states (python tuple, numpy legacy tuple, Generator bit_generator dict, torch), numpy arrays
    of every dtype used, numpy scalars, empty bytes, and the DT family's Trajectory replay."""
    rng = np.random.default_rng(3)
    trajectory = Trajectory(rng.normal(size=(4, 3)).astype(np.float32), rng.uniform(-1, 1, (4, 2)).astype(np.float32), np.zeros(4, np.float32), np.arange(4), np.zeros(4, bool), "expert", 7)
    bundle = {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "generator": rng.bit_generator.state,
        "torch": torch.get_rng_state(),
        "weights": {"w": torch.randn(3, 2)},
        "arrays": [np.arange(5).astype(d) for d in (np.int64, np.int32, np.uint8, np.float64, np.float32, np.bool_)],
        "scalars": (np.float32(0.5), np.int64(3), float("nan")),
        "nothing": b"",
        "replay": [trajectory],
    }
    folder = RunFolder(tmp_path / "run")
    folder.save_checkpoint(bundle)
    loaded = folder.load_checkpoint()
    assert pickle.dumps(loaded["python"]) == pickle.dumps(bundle["python"])
    assert loaded["generator"] == bundle["generator"] and loaded["nothing"] == b""
    assert all(np.array_equal(a, b) for a, b in zip(loaded["numpy"][1:2], bundle["numpy"][1:2], strict=True)) and loaded["numpy"][0] == "MT19937"
    assert torch.equal(loaded["torch"], bundle["torch"]) and torch.equal(loaded["weights"]["w"], bundle["weights"]["w"])
    assert [a.dtype for a in loaded["arrays"]] == [a.dtype for a in bundle["arrays"]]
    assert type(loaded["scalars"][0]) is np.float32 and loaded["scalars"][1] == 3
    got = loaded["replay"][0]
    assert isinstance(got, Trajectory) and got.quality == "expert" and got.reset_seed == 7
    assert all(np.array_equal(getattr(got, f), getattr(trajectory, f)) for f in ("observations", "actions", "stages"))


def test_a_plugin_type_loads_once_allowed(tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoint_file, "CHECKPOINT_TYPES", list(checkpoint_file.CHECKPOINT_TYPES))
    folder = RunFolder(tmp_path / "run")
    folder.save_checkpoint({"method": PluginState(3, np.ones(2))})
    with pytest.raises(UserError, match="PluginState"):
        folder.load_checkpoint()
    checkpoint_file.allow_in_checkpoints(PluginState)
    assert folder.load_checkpoint()["method"].steps == 3


def test_a_zeroed_checkpoint_is_damaged_not_refused(tmp_path):
    folder = RunFolder(tmp_path / "run")
    folder.save_checkpoint({"n": 1})
    folder.save_checkpoint({"n": 2})
    folder.last_checkpoint.write_bytes(bytes(4096))  # a crash's zeroed blocks
    assert folder.load_checkpoint() == {"n": 1}

