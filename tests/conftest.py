import os
import signal
import sys

import pytest

os.environ.setdefault("HARNESS_QUIET", "1")
# small models on a shared 2-core CI machine: one torch thread per run (the derived default,
# cores / jobs at once, would give a single run both cores; tests/test_threads_per_job.py unsets this)
os.environ.setdefault("HARNESS_TORCH_THREADS", "1")


@pytest.fixture(scope="session", autouse=True)
def _register_toy_task():
    import tests.toy_task  # noqa: F401  registers "toy_reach"


@pytest.fixture(scope="session", autouse=True)
def _no_committed_learning_verdicts():
    """Reports built by tests mark no method unless the test gives --learning-verdicts: the
    committed reports/credibility/verdicts.yaml is for the committed reports (their re-render
    test names it). Session-wide, so module-scoped report fixtures see it too."""
    import harness.report.learning_verdicts as verdicts

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(verdicts, "DEFAULT_FILE", verdicts.DEFAULT_FILE.parent / "no-such-verdicts-file.yaml")
        yield


@pytest.fixture
def results_dir(tmp_path):
    return tmp_path / "results"


@pytest.fixture
def data_dir(tmp_path):
    return tmp_path / "data"


@pytest.fixture
def one_torch_thread():
    """One intra-op torch thread for the test, as the harness runs methods (small models are far
    slower with two threads on a busy 2-core machine)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(autouse=True)
def _restore_stop_signal_handlers():
    """A test that runs a job in this process installs the job's SIGINT/SIGTERM handlers
    (harness/launch/job_file.py); put the previous ones back, so a later test's Ctrl-C is Python's."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    # Every test starts with Python's own Ctrl-C: SIGINT unblocked and handled by
    # default_int_handler, set through sigaction again (a library that ignored or blocked it at
    # the C level, where getsignal cannot see it, would otherwise make a Ctrl-C test here, and the
    # subprocesses a test starts, which inherit an ignored or blocked SIGINT, deaf to it).
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    for s, handler in saved.items():
        if handler is not None:  # None: a handler installed outside Python, left as it is
            signal.signal(s, handler)
    job_file = sys.modules.get("harness.launch.job_file")
    if job_file is not None:
        job_file.reset_stopping()  # a stop signal a test sent must not stop a later test's jobs
