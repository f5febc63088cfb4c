"""GPU and cluster readiness, checked on the CPU (CUDA branches run where a GPU is present):
RNG states round trip (CUDA generators included where available), determinism switches, torch
threads per job, the GPUs a Ray or Slurm launch asks for, and the one-line errors of
--device / --sim-backend / bench --device."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import torch

from harness.errors import UserError
from harness.launch.ray_launcher import ray_gpus_for, remote_options
from harness.launch.slurm import SlurmOptions, check_slurm_device
from harness.launch.threads_per_job import threads_per_job
from harness.protocol.determinism import apply_determinism, resolve_deterministic
from harness.protocol.rng_state import capture_rng_state, restore_rng_state, seed_everything


def _draws() -> list:
    out = [random.random(), float(np.random.rand()), torch.rand(3).tolist(), torch.nn.functional.dropout(torch.ones(8), 0.5).tolist()]
    if torch.cuda.is_available():
        out += [torch.rand(3, device="cuda").tolist(), torch.nn.functional.dropout(torch.ones(8, device="cuda"), 0.5).tolist()]
    return out


def test_rng_state_round_trip_includes_every_cuda_generator_where_available():
    seed_everything(3)
    _draws()
    state = capture_rng_state()
    assert ("cuda" in state) == torch.cuda.is_available()  # _draws() used CUDA where it exists
    if torch.cuda.is_available():
        assert len(state["cuda"]) == torch.cuda.device_count()
    expected = _draws()
    _draws()  # move every generator on
    restore_rng_state(state)
    assert _draws() == expected
    # a checkpoint written where CUDA was (its "cuda" entry) restores its CPU generators anywhere
    restore_rng_state(state | {"cuda": state.get("cuda", [torch.zeros(16, dtype=torch.uint8)])})
    assert _draws()[:4] == expected[:4]


def test_deterministic_mode_defaults_on_for_cpu_off_for_cuda_and_sets_the_switches():
    assert resolve_deterministic("cpu", None) and not resolve_deterministic("cuda", None)
    assert resolve_deterministic("cuda", True) and not resolve_deterministic("cpu", False)
    try:
        apply_determinism(True)
        assert torch.are_deterministic_algorithms_enabled() and torch.backends.cudnn.deterministic and not torch.backends.cudnn.benchmark
        import os

        assert os.environ["CUBLAS_WORKSPACE_CONFIG"] in (":4096:8", ":16:8")
        apply_determinism(False)
        assert not torch.are_deterministic_algorithms_enabled() and not torch.backends.cudnn.deterministic
    finally:
        apply_determinism(False)


def test_threads_per_job_derive_from_cores_and_jobs_at_once(monkeypatch):
    monkeypatch.delenv("HARNESS_TORCH_THREADS", raising=False)
    assert threads_per_job("local", pending_jobs=1, workers=None, cores=16) == 16  # one run: every core
    assert threads_per_job("local", pending_jobs=10, workers=4, cores=16) == 4
    assert threads_per_job("local", pending_jobs=10, workers=None, cores=16) == 1  # default workers = cores
    assert threads_per_job("local", pending_jobs=3, workers=8, cores=16) == 5  # 3 jobs at once
    assert threads_per_job("local", pending_jobs=4, workers=4, cores=2) == 1
    assert threads_per_job("slurm", 10, 5, slurm_cpus=6) == 6
    assert threads_per_job("ray", 10, 5, ray_cpus=2.5) == 2
    assert threads_per_job("local", 10, 4, requested=3, cores=16) == 3
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "2")
    assert threads_per_job("local", 1, None, cores=16) == 2
    assert threads_per_job("local", 1, None, requested=5, cores=16) == 5
    with pytest.raises(UserError, match="--threads-per-job 0"):
        threads_per_job("local", 1, None, requested=0)


def test_ray_requests_gpus_for_cuda_jobs_and_fractions():
    assert ray_gpus_for("cuda", None, cluster_gpus=4) == 1.0
    assert ray_gpus_for("cuda", 0.25, cluster_gpus=4) == 0.25
    assert ray_gpus_for("auto", None, cluster_gpus=4) == 1.0  # auto on a GPU cluster: not a silent CPU run
    assert ray_gpus_for("auto", None, cluster_gpus=0) == 0.0
    assert ray_gpus_for("cpu", None, cluster_gpus=4) == 0.0
    assert remote_options(2.0, 0.25) == {"num_cpus": 2.0, "num_gpus": 0.25, "max_retries": 1, "retry_exceptions": False}
    for device, gpus, cluster, needle in (("cuda", None, 0, "has no GPUs"), ("auto", 1.5, 4, "whole number"), ("cpu", 0.5, 4, "--device cpu"), ("cuda", -1, 4, ">= 0")):
        with pytest.raises(UserError, match=needle):
            ray_gpus_for(device, gpus, cluster)


def test_slurm_cuda_jobs_need_a_profile_that_requests_a_gpu():
    with pytest.raises(UserError, match="requests no GPU"):
        check_slurm_device(SlurmOptions.load("default"), "cuda")
    check_slurm_device(SlurmOptions.load("gpu"), "cuda")
    check_slurm_device(SlurmOptions.load("default", gres="gpu:a100:1"), "cuda")
    check_slurm_device(SlurmOptions.load("default"), "auto")


def _cli_error(capsys, *args: str) -> str:
    from harness.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(list(args))
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert exit_info.value.code == 2 and len(lines) == 1, lines
    return lines[0]


def test_device_options_are_one_line_errors(capsys, tmp_path):
    base = ("run", "--method", "bc", "--budget", "smoke", "--results", str(tmp_path / "r"))
    assert "simulates on the CPU only" in _cli_error(capsys, *base, "--task", "toy_reach", "--sim-backend", "gpu")
    assert "unknown sim backend 'tpu'" in _cli_error(capsys, *base, "--task", "toy_reach", "--sim-backend", "tpu")
    assert "--ray-gpus 0.5 with --device cpu" in _cli_error(capsys, *base, "--task", "toy_reach", "--launcher", "ray", "--device", "cpu", "--ray-gpus", "0.5")
    assert "bench dpp: no --device" in _cli_error(capsys, "bench", "dpp", "--device", "cpu")
    if not torch.cuda.is_available():
        assert "--device cuda: no CUDA device" in _cli_error(capsys, "bench", "encoder", "--device", "cuda")
        assert "--device cuda: no CUDA device" in _cli_error(capsys, *base, "--task", "toy_reach", "--device", "cuda")
    assert not (tmp_path / "r").exists()


def test_outcome_table_shows_the_device():
    from rich.console import Console

    from harness.launch.outcomes import JobOutcome, outcomes_table

    console = Console(width=160, record=True)
    console.print(outcomes_table([JobOutcome("smoke/toy_reach/bc/default/seed0", "done", device="cuda", launcher="local")], width=160))
    text = console.export_text()
    assert "device" in text and "cuda" in text


def test_a_segment_names_the_cpu_and_a_resume_on_another_instruction_set_warns():
    """Each segment records the CPU model and torch's CPU dispatch level: two CPUs whose kernels
    differ give records that differ in the last digits, so a resume across them is noted (not
    refused: same device kind) and a resume on the same CPU notes nothing."""
    from harness.records.device_segments import check_resume, new_segment

    segment = new_segment("cpu", True, 1, "cpu", "default")
    assert segment["cpu_capability"] == torch.backends.cpu.get_cpu_capability() and segment["cpu"]
    boot = Path("/proc/sys/kernel/random/boot_id")
    assert segment["boot"] == (boot.read_text().strip() if boot.exists() else "")  # harness plan's machine
    assert check_resume("r", [dict(segment)], segment, allow=False) == []
    other = dict(segment, cpu_capability="AVX2" if segment["cpu_capability"] != "AVX2" else "AVX512")
    notes = check_resume("r", [other], segment, allow=False)
    assert len(notes) == 1 and notes[0].startswith("warning: cpu_capability was") and "records may differ" in notes[0]
    old = {k: v for k, v in segment.items() if k not in ("cpu", "cpu_capability")}  # recorded before the fields existed
    assert check_resume("r", [old], segment, allow=False) == []
