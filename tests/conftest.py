"""Shared fixtures: the real Baxter (example-robot-data) and the small test robot in urdf/; the
real Kinect v1 recordings (BAXTER_GUARD_KINECT_DATA, else the shared fixtures beside the checkout)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from baxter_guard.config import RobotConfig
from baxter_guard.robot import Robot, load_robot

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
SHARED_KINECT_DATA = Path(__file__).resolve().parents[2] / "shared" / "fixtures" / "kinect-v1"
if "BAXTER_GUARD_KINECT_DATA" not in os.environ and SHARED_KINECT_DATA.is_dir():
    os.environ["BAXTER_GUARD_KINECT_DATA"] = str(SHARED_KINECT_DATA)


def kinect_data() -> Path:
    """The real Kinect v1 data folder, or a skip that says where it was looked for."""
    value = os.environ.get("BAXTER_GUARD_KINECT_DATA")
    if not value or not Path(value).is_dir():
        pytest.skip(f"real Kinect v1 data absent: set BAXTER_GUARD_KINECT_DATA or provide {SHARED_KINECT_DATA}")
    return Path(value)


@pytest.fixture(scope="session")
def baxter() -> Robot:
    return load_robot(RobotConfig(name="baxter"))


@pytest.fixture(scope="session")
def test_robot() -> Robot:
    return load_robot(RobotConfig(name="test_dual_arm", urdf=URDF_DIR / "test_dual_arm.urdf"))
