"""The Ray launcher against a real local Ray instance (one per module: Ray starts slowly)."""

import pytest

from harness.launch import launch_jobs
from harness.spec import RunSpec
from harness.store import DONE, RunStore


@pytest.fixture(autouse=True)
def one_torch_thread(monkeypatch):
    """Small models on shared cores: one torch thread is several times faster than two."""
    monkeypatch.setenv("HARNESS_TORCH_THREADS", "1")


ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def ray_instance():
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=80 * 1024 * 1024, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_ray_tasks_run_jobs_skip_done_and_report_failures(ray_instance, results_dir, data_dir):
    good = [RunSpec("bc", "toy_reach", seed, "smoke") for seed in (0, 1)]
    bad = RunSpec("bc", "toy_reach_faulty", 0, "smoke")  # the env raises in train()
    outcomes = launch_jobs(good + [bad], "ray", 2, results_dir, data_dir, "cpu", imports=["tests.toy_task"], show_progress=False)
    assert [o.state for o in outcomes] == ["done", "done", "failed"]
    assert "simulated env fault" in outcomes[2].reason
    assert all(o.launcher == "ray" for o in outcomes)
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
