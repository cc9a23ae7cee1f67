"""Shared fixtures: the real Baxter (example-robot-data) and the small test robot in urdf/."""

from __future__ import annotations

from pathlib import Path

import pytest

from baxter_guard.config import RobotConfig
from baxter_guard.robot import Robot, load_robot

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


@pytest.fixture(scope="session")
def baxter() -> Robot:
    return load_robot(RobotConfig(name="baxter"))


@pytest.fixture(scope="session")
def test_robot() -> Robot:
    return load_robot(RobotConfig(name="test_dual_arm", urdf=URDF_DIR / "test_dual_arm.urdf"))
