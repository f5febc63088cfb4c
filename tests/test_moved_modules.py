"""The module paths issue #29's layout moved (tasks/ by family, harness/ by concern, benchmarks/
without `bench_`) keep working where a user may hold them, for one release: job files and
$HARNESS_IMPORTS naming an old module (harness.plugins.MOVED_MODULES), the documented
`python -m tasks.robosuite_replay`, and the class path DT checkpoints pickle."""

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from harness.plugins import MOVED_MODULES, import_modules

REPO = Path(__file__).resolve().parent.parent
SHIMS = {"tasks.robosuite_replay"}  # old paths a doc names, kept as modules that forward and warn


def _exists(name: str) -> bool:
    """A module of this checkout (by its file, not by import: an editable install of another
    checkout would answer for an old path that this one no longer has)."""
    path = REPO.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def test_every_moved_module_has_a_new_home_and_only_the_shims_keep_the_old_path():
    assert [old for old, new in MOVED_MODULES.items() if not _exists(new)] == []
    assert sorted(old for old in MOVED_MODULES if _exists(old)) == sorted(SHIMS)


def test_a_job_naming_a_moved_module_imports_its_new_one_and_says_so():
    with pytest.warns(DeprecationWarning) as caught:
        import_modules(["tasks.real_tasks", "harness.offline_logs"])
    assert [str(w.message).split(" (")[0] for w in caught] == ["module 'tasks.real_tasks' moved to 'tasks.mycobot.tasks'", "module 'harness.offline_logs' moved to 'harness.logs.cache'"]
    assert "tasks.mycobot.tasks" in sys.modules and "harness.logs.cache" in sys.modules


def test_the_old_replay_module_forwards_and_warns():
    sys.modules.pop("tasks.robosuite_replay", None)
    with pytest.warns(DeprecationWarning, match=r"tasks\.robosuite\.replay"):
        old = importlib.import_module("tasks.robosuite_replay")
    new = importlib.import_module("tasks.robosuite.replay")
    assert old.replay_file is new.replay_file and old.replay_demo is new.replay_demo and old.main is new.main


def test_python_m_the_old_replay_path_still_runs_and_names_the_new_one():
    proc = subprocess.run([sys.executable, "-m", "tasks.robosuite_replay"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "DeprecationWarning" in proc.stderr and "python -m tasks.robosuite.replay" in proc.stderr


def test_dt_checkpoints_pickle_trajectories_by_a_path_that_stays():
    """The DT family's last.pt pickles its replay buffer's `Trajectory` objects by class path, so a
    run checkpointed before a move resumes only while that path imports: it stays harness.dataset."""
    from harness.dataset import OfflineDataset, Trajectory

    assert (Trajectory.__module__, OfflineDataset.__module__) == ("harness.dataset", "harness.dataset")
