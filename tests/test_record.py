"""`baxter-guard record` against a real ROS master: frames published on the depth topic with
joint states come back from the recording exactly, matched to their joint states."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from baxter_guard.io.recording import Recording
from conftest import URDF_DIR
from scenes import T_CAMERA_BASE, joints, rendered
from test_daemon import ANALYTIC, DEPTH_TOPIC, write_inputs
from test_ros_bridge import Peer, image_fields, ros_env, send_joints  # noqa: F401  (ros_env is a fixture)

pytestmark = [pytest.mark.ros, pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning")]


def test_record_writes_what_was_published(ros_env, test_robot, tmp_path):
    robot = {"name": "test_dual_arm", "urdf": URDF_DIR / "test_dual_arm.urdf"}
    args = write_inputs(tmp_path, robot, ANALYTIC, T_CAMERA_BASE)
    code = "from baxter_guard.cli import main; main()"
    recorder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            code,
            "record",
            "--source",
            "ros",
            "--depth-topic",
            DEPTH_TOPIC,
            "-o",
            str(tmp_path / "rec"),
            "--frames",
            "3",
            *args,
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    peer = Peer(ros_env)
    q = joints(test_robot)
    depths = [rendered(test_robot, ANALYTIC, gap_m=gap)[2].depth for gap in (0.2, 0.1, 0.05)]
    try:
        peer("advertise", "/robot/joint_states", type="sensor_msgs/JointState")
        peer("advertise", DEPTH_TOPIC, type="sensor_msgs/Image")
        deadline = time.monotonic() + 20
        sent = 0
        while recorder.poll() is None and time.monotonic() < deadline:  # resend until the recorder has subscribed
            t = 50.0 + sent / 30
            send_joints(peer, t, test_robot.joint_names, q + 0.01 * (sent % 3))
            time.sleep(0.03)
            peer("publish", DEPTH_TOPIC, fields=image_fields(t, depths[sent % 3], "16UC1"))
            sent += 1
            time.sleep(0.1)
    finally:
        peer.close()
        if recorder.poll() is None:
            recorder.kill()
    _, stderr = recorder.communicate(timeout=10)
    assert recorder.returncode == 0, stderr
    recording = Recording.open(tmp_path / "rec")
    assert len(recording) == 3
    assert recording.meta.robot == "test_dual_arm" and recording.meta.width == ANALYTIC.width
    np.testing.assert_allclose(recording.meta.T_camera_base, T_CAMERA_BASE, atol=1e-12)
    for frame in recording:
        k = int(round((frame.t - 50.0) * 30)) % 3  # which image and joint offset were sent at this stamp
        assert np.array_equal(frame.depth, depths[k])
        np.testing.assert_allclose(frame.joints, q + 0.01 * k, atol=1e-12)
