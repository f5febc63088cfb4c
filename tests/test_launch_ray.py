"""The Ray launcher against a real local Ray instance (one per module: Ray starts slowly)."""

import pytest
import torch

from harness.launch import launch_jobs
from harness.protocol.spec import RunSpec
from harness.records.store import DONE, RunStore


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def ray_instance():
    # one GPU declared to Ray (none is needed: Ray only books it), so that GPU requests can be seen
    ray.init(num_cpus=2, num_gpus=1, include_dashboard=False, object_store_memory=80 * 1024 * 1024, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_ray_tasks_run_jobs_skip_done_and_report_failures(ray_instance, results_dir, data_dir):
    good = [RunSpec("bc", "toy_reach", seed, "smoke") for seed in (0, 1)]
    bad = RunSpec("bc", "toy_reach_faulty", 0, "smoke")  # the env raises in train()
    outcomes = launch_jobs(good + [bad], "ray", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)
    assert [o.state for o in outcomes] == ["done", "done", "failed"]
    assert "simulated env fault" in outcomes[2].reason
    assert all(o.launcher == "ray" for o in outcomes)
    assert all("GPU" not in o.extra["ray_resources"] and o.device == "cpu" for o in outcomes[:2])  # --device cpu books no GPU
    store = RunStore(results_dir)
    assert all(store.folder(s).state() == DONE for s in good)
    # Ray ran them in its own worker processes (the local instance the fixture started)
    assert ray.is_initialized()
    again = launch_jobs(good + [bad], "ray", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)
    assert [o.state for o in again] == ["skipped", "skipped", "failed"]


def test_sweep_workers_on_ray(ray_instance, tmp_path, data_dir):
    from harness.sweep.cli import build_config, run_sweep

    config = build_config(None, None, "bc_smoke_test", 2, 1, None, None, None, None, tmp_path / "results", data_dir, "cpu", [], "test", imports=["tests.toy_task"])
    result = run_sweep(config, "ray", 2, show_progress=False)
    assert result.finished == 2 and result.counts["COMPLETE"] + result.counts["PRUNED"] == 2
    assert sum(result.counts.values()) == 2
    assert (result.out_dir / "trials.csv").exists()


def test_ray_tasks_reserve_the_gpus_asked_for(ray_instance, results_dir, data_dir):
    """--device auto on a cluster with a GPU books one per job by default (not a silent CPU
    run), a fraction when asked; --device cpu books none. Each task reports what Ray gave it;
    torch here is the CPU build, so `auto` still resolves to cpu on the node."""
    specs = [RunSpec("bc", "toy_reach", seed, "smoke") for seed in (0, 1)]
    half = launch_jobs(specs[:1], "ray", 1, results_dir, data_dir, "auto", ray_gpus_per_job=0.5, imports=["tests.toy_task"], show_progress=False)
    assert half[0].state == "done" and half[0].extra["ray_resources"].get("GPU") == 0.5
    assert half[0].device == ("cuda" if torch.cuda.is_available() else "cpu")  # a local instance: the same torch
    whole = launch_jobs(specs[1:], "ray", 1, results_dir, data_dir, "auto", imports=["tests.toy_task"], show_progress=False)
    assert whole[0].state == "done" and whole[0].extra["ray_resources"].get("GPU") == 1.0
