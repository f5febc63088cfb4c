"""Job files (and sweep worker configs) are data, not code (issue #30 item 9): their `env` may
set only HARNESS_* variables, and their `imports` may name only modules the launching process
imports itself ($HARNESS_IMPORTS, or already imported), so a module planted in the current
directory is never imported by a worker."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from harness.errors import UserError
from harness.launch.job_file import JobFile
from harness.protocol.spec import RunSpec
from harness.sweep.study import SweepConfig
from tests.cli_helpers import ROOT

SPEC = RunSpec("bc", "toy_reach", 0, "smoke")


def _job(tmp_path, imports=(), env=None):
    job = JobFile(SPEC, str(tmp_path / "results"), str(tmp_path / "data"), "cpu", imports=list(imports), env=env or {"HARNESS_QUIET": "1"})
    return job.write()


def _planted_module(folder, name="planted_plugin"):
    """A module in `folder` that, once imported, leaves a marker file: what a crafted job names."""
    (folder / f"{name}.py").write_text(f"open({str(folder / 'imported')!r}, 'w').close()\n")
    return folder / "imported"


@pytest.mark.parametrize("name", ["LD_PRELOAD", "PYTHONPATH", "PATH", "harness_quiet"])
def test_a_job_file_setting_a_non_harness_variable_is_refused(tmp_path, name):
    path = _job(tmp_path, env={"HARNESS_QUIET": "1", name: "/tmp/evil.so"})
    with pytest.raises(UserError) as refused:
        JobFile.read(path)
    assert "\n" not in str(refused.value) and repr(name) in str(refused.value) and "HARNESS_*" in str(refused.value)


def test_a_job_file_may_import_only_the_launching_process_modules(tmp_path, monkeypatch):
    marker = _planted_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("HARNESS_IMPORTS", raising=False)
    path = _job(tmp_path, imports=["tests.toy_task", "planted_plugin"])
    with pytest.raises(UserError, match="'planted_plugin'"):
        JobFile.read(path)
    assert not marker.exists() and "planted_plugin" not in sys.modules
    assert JobFile.read(_job(tmp_path / "other", imports=["tests.toy_task"])).imports == ["tests.toy_task"]  # already imported here
    assert JobFile.read(path, allowed_imports=["planted_plugin"]).imports[-1] == "planted_plugin"  # a launcher's own list
    monkeypatch.setenv("HARNESS_IMPORTS", "planted_plugin")
    assert JobFile.read(path).imports[-1] == "planted_plugin"
    assert not marker.exists()  # reading a job file imports nothing


def test_the_worker_refuses_a_job_naming_a_module_planted_in_its_directory_exit_2(tmp_path):
    """The attack as it was: `python -m harness.launch.job_file JOB.json` run in a folder holding
    the job's module (the current directory comes first on sys.path)."""
    marker = _planted_module(tmp_path)
    path = _job(tmp_path, imports=["planted_plugin"])
    env = {k: v for k, v in os.environ.items() if k != "HARNESS_IMPORTS"} | {"PYTHONPATH": str(ROOT)}
    result = subprocess.run([sys.executable, "-m", "harness.launch.job_file", str(path)], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert result.returncode == 2, result.stderr + result.stdout
    # runpy's RuntimeWarning (harness.launch imports job_file before `-m` runs it) is not the harness's output
    lines = [line for line in result.stderr.strip().splitlines() if "RuntimeWarning" not in line]
    assert len(lines) == 1 and "planted_plugin" in lines[0]
    assert not marker.exists() and not (tmp_path / "results" / SPEC.run_id).exists()


def test_a_sweep_worker_config_is_checked_as_a_job_file_is(tmp_path, monkeypatch):
    monkeypatch.delenv("HARNESS_IMPORTS", raising=False)
    base = {"study": "s", "storage": "x.log", "method": "bc", "task": "toy_reach", "budget": "smoke", "mode": "grid", "cap": 1, "seeds": [0], "space_path": "s.yaml", "results": str(tmp_path)}
    for extra, bad in (({"env": {"LD_PRELOAD": "/tmp/evil.so"}}, "'LD_PRELOAD'"), ({"imports": ["planted_plugin"]}, "'planted_plugin'")):
        path = tmp_path / "worker.json"
        path.write_text(json.dumps(base | extra))
        with pytest.raises(UserError, match=bad):
            SweepConfig.read(path)
    path.write_text(json.dumps(base | {"env": {"HARNESS_QUIET": "1"}, "imports": ["tests.toy_task"]}))
    assert SweepConfig.read(path).imports == ["tests.toy_task"]

