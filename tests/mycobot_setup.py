"""What the myCobot tests share: a config for the fake firmware's pty (tests/fake_mycobot.py) and
the fixtures that make one (each test with its own port locks and stop latches)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from harness.registry import get_task
from tests.fake_mycobot import FakeMyCobot

EXAMPLE = Path(__file__).resolve().parent.parent / "tasks" / "mycobot" / "mycobot280.example.yaml"
HOME = [190.0, 0.0, 150.0, -180.0, 0.0, -45.0]


def write_config(path: Path, port: str, **changes) -> Path:
    config = yaml.safe_load(EXAMPLE.read_text())
    config |= {"port": port, "control_hz": 50, "step_mm": 30, "step_deg": 15, "home": HOME, "home_step_mm": 10}
    config |= changes
    path.write_text(yaml.safe_dump(config))
    return path


@pytest.fixture(autouse=True)
def arm_state_dir(tmp_path, monkeypatch):
    """Each test's own port locks and stop latches (pty names are reused between tests)."""
    monkeypatch.setenv("HARNESS_MYCOBOT_STATE_DIR", str(tmp_path / "arm_state"))
    return tmp_path / "arm_state"


@pytest.fixture
def arm_config(tmp_path, monkeypatch):
    """A fake arm (an object between the fingers) and a config pointing at its pty."""
    fake = FakeMyCobot(start_coords=tuple(HOME))
    fake.object_width = 30.0
    path = write_config(tmp_path / "mycobot280.yaml", fake.port)
    monkeypatch.setenv("HARNESS_MYCOBOT_CONFIG", str(path))
    yield fake, path
    fake.close()


@pytest.fixture
def env(arm_config):
    fake, _ = arm_config
    environment = get_task("target_grasp_real").make_env(40, announce=lambda line: None)
    yield fake, environment
    environment.close()
