"""The ROS 1 bridge against a real ROS master on 127.0.0.1: the bridge runs in this process, its
counterpart (publishers and subscribers) in tests/ros_peer.py, since rospy allows one node a process."""

from __future__ import annotations

import base64
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rosgraph
import rospy
from sensor_msgs.msg import Image
from visualization_msgs.msg import Marker

from baxter_guard.config import CameraConfig
from baxter_guard.result import LABEL_OBSTACLE, LABEL_ROBOT, ArmResult, FrameResult
from baxter_guard.ros import (
    DepthImageError,
    JointCommand,
    JointHistory,
    JointStateError,
    RosBridge,
    depth_from_image,
    init_node,
    master_online,
)
from baxter_guard.ros.joint_command import JOINT_COMMAND_MD5

# rospy's own threads still call the deprecated Condition.notifyAll.
pytestmark = pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning")

PEER = Path(__file__).with_name("ros_peer.py")
JOINTS = ["head_pan", "left_s0", "left_s1", "right_s0", "right_s1"]
ARM_JOINTS = {"left": ["left_s0", "left_s1"], "right": ["right_s0", "right_s1"]}
CAMERA = CameraConfig(width=8, height=6, fx=10.0, fy=10.0, cx=3.5, cy=2.5)
DEPTH_TOPIC = "/camera/depth/image_raw"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def bridge_publishes_to_peer(topic: str) -> bool:
    """True once the bridge's publisher on `topic` counts the peer's connection. The peer's subscriber
    counts it first (when the publisher's reply header arrives, just before the publisher adds the
    connection), and a message published in between reaches nobody."""

    def connected() -> bool:
        publisher = rospy.impl.registration.get_topic_manager().get_publisher_impl(topic)
        return publisher is not None and publisher.get_num_connections() > 0

    return wait_until(connected)


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory):
    """A ROS master of its own on a free port; the ROS variables point this process at it."""
    home = tmp_path_factory.mktemp("ros_home")
    port = free_port()
    env = {
        "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
        "ROS_IP": "127.0.0.1",
        "ROS_HOSTNAME": "localhost",
        "ROS_HOME": str(home),
        "ROS_LOG_DIR": str(home / "log"),
    }
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    master = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        assert wait_until(lambda: rosgraph.is_master_online(f"http://127.0.0.1:{port}"), 15), "rosmaster did not start"
        yield dict(os.environ)
    finally:
        master.terminate()
        master.wait(10)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class Peer:
    def __init__(self, env):
        self.process = subprocess.Popen(
            [sys.executable, str(PEER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            text=True,
        )

    def __call__(self, op: str, topic: str, **fields) -> dict:
        self.process.stdin.write(json.dumps({"op": op, "topic": topic, **fields}) + "\n")
        self.process.stdin.flush()
        for line in self.process.stdout:
            if line.startswith("@@ "):
                answer = json.loads(line[3:])
                assert answer["ok"], f"peer: {op} {topic} failed: {answer}"
                return answer
        raise AssertionError(f"peer exited (code {self.process.wait()}) during {op} {topic}")

    def received(self, topic: str, count: int = 1) -> list[dict]:
        return self(op="received", topic=topic, count=count, timeout=5.0)["messages"]

    def close(self):
        self.process.stdin.close()
        self.process.wait(10)


@pytest.fixture(scope="module")
def bridge(ros_env):
    init_node("baxter_guard_test")
    b = RosBridge(
        JOINTS,
        CAMERA,
        depth_topic=DEPTH_TOPIC,
        ignored_joints=("torso_t0",),
        command=True,
        arm_joints=ARM_JOINTS,
        reject_log_interval_s=0.0,
    )
    yield b
    b.close()
    rospy.signal_shutdown("bridge tests done")


@pytest.fixture(scope="module")
def peer(ros_env, bridge):
    p = Peer(ros_env)
    p("advertise", "/robot/joint_states", type="sensor_msgs/JointState")
    p("advertise", DEPTH_TOPIC, type="sensor_msgs/Image")
    yield p
    p.close()


def send_joints(peer, stamp: float, names, positions):
    peer("publish", "/robot/joint_states", fields={"stamp": stamp, "name": list(names), "position": list(positions)})


def image_fields(stamp: float, array: np.ndarray, encoding: str) -> dict:
    height, width = array.shape
    return {
        "stamp": stamp,
        "encoding": encoding,
        "width": width,
        "height": height,
        "is_bigendian": 0,
        "step": width * array.itemsize,
        "data_b64": base64.b64encode(array.tobytes()).decode(),
    }


def has_stamp(bridge, stamp: float) -> bool:
    """Whether the bridge's newest joint state has `stamp` (to the nanoseconds of a ROS time)."""
    newest = bridge.latest_joints()
    return newest is not None and abs(newest[0] - stamp) < 1e-6


def test_a_master_that_never_answers_is_offline_after_the_timeout(monkeypatch):
    """A host that accepts the connection but never replies (a hung master) would block rosgraph's
    check for the operating system's TCP timeout; master_online gives up after timeout_s."""
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(1)  # connections complete in the backlog; nothing is ever read or answered
        monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{silent.getsockname()[1]}")
        started = time.monotonic()
        assert master_online(timeout_s=0.3) is False
        assert 0.25 < time.monotonic() - started < 3.0
    assert socket.getdefaulttimeout() is None  # restored


def test_joint_command_type_and_md5():
    assert JointCommand._type == "baxter_core_msgs/JointCommand"
    assert JointCommand._md5sum == JOINT_COMMAND_MD5 == "19bfec8434dd568ab3c633d187c36f2e"
    assert JointCommand.__slots__ == ["mode", "command", "names"]
    assert (JointCommand.POSITION_MODE, JointCommand.VELOCITY_MODE, JointCommand.TORQUE_MODE) == (1, 2, 3)


def test_history_matches_nearest_stamp_and_merges_partial_states():
    history = JointHistory(["a", "b"], ignored=["fixed"])
    assert not history.add(1.0, ["a"], [0.1])  # b never seen: no complete vector yet
    assert history.add(1.1, ["b", "fixed"], [0.2, 9.0])
    assert history.add(1.2, ["a"], [0.3])
    stamp, joints = history.nearest(1.17, tolerance_s=0.05)
    assert stamp == 1.2 and joints.tolist() == [0.3, 0.2]
    assert history.nearest(1.12, tolerance_s=0.05)[1].tolist() == [0.1, 0.2]
    assert history.nearest(1.5, tolerance_s=0.05) is None
    with pytest.raises(JointStateError, match=r"unknown joints \['c'\]"):
        history.add(1.3, ["c"], [0.0])
    with pytest.raises(JointStateError, match="older than the newest"):
        history.add(1.0, ["a"], [0.0])


def test_depth_decoding_errors_name_the_value():
    msg = Image(encoding="rgb8", width=8, height=6, step=24, data=bytes(144))
    with pytest.raises(DepthImageError, match="'rgb8'"):
        depth_from_image(msg, 8, 6)
    msg = Image(encoding="16UC1", width=8, height=6, step=16, data=bytes(95))
    with pytest.raises(DepthImageError, match="95 data bytes"):
        depth_from_image(msg, 8, 6)


@pytest.mark.ros
def test_joint_states_are_matched_and_bad_ones_skipped(bridge, peer, caplog):
    send_joints(peer, 10.0, ["torso_t0", *JOINTS], [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert wait_until(lambda: has_stamp(bridge, 10.0))
    assert bridge.latest_joints()[1].tolist() == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert bridge.joint_state_age() < 5.0

    before = bridge.rejected.counts.get("joint state", 0)
    send_joints(peer, 10.01, ["left_s0", "bogus_joint"], [1.0, 2.0])
    send_joints(peer, 10.02, ["left_s0"], [-0.7])  # a partial state updates one joint
    assert wait_until(lambda: has_stamp(bridge, 10.02))
    assert bridge.rejected.counts["joint state"] == before + 1
    assert "unknown joints ['bogus_joint']" in caplog.text
    assert bridge.latest_joints()[1].tolist() == [0.1, -0.7, 0.3, 0.4, 0.5]
    assert bridge.joints_at(10.004)[0] == 10.0


@pytest.mark.ros
@pytest.mark.parametrize("encoding", ["16UC1", "32FC1"])
def test_depth_image_is_decoded_with_the_nearest_joints(bridge, peer, encoding):
    base = 20.0 if encoding == "16UC1" else 30.0
    send_joints(peer, base, JOINTS, [1.0, 1.1, 1.2, 1.3, 1.4])
    send_joints(peer, base + 0.1, JOINTS, [2.0, 2.1, 2.2, 2.3, 2.4])
    assert wait_until(lambda: has_stamp(bridge, base + 0.1))
    depth_mm = np.arange(48, dtype=np.uint16).reshape(6, 8) * 100
    depth_mm[0, 0] = 0
    sent = depth_mm if encoding == "16UC1" else depth_mm.astype(np.float32) / 1000
    if encoding == "32FC1":
        sent[0, 0] = np.nan  # no reading
    peer("publish", DEPTH_TOPIC, fields=image_fields(base + 0.02, sent, encoding))
    frame = bridge.wait_frame(5.0)
    assert frame is not None
    assert frame.depth.dtype == np.uint16 and np.array_equal(frame.depth, depth_mm)
    assert frame.t == pytest.approx(base + 0.02) and frame.joints_t == base
    assert frame.joints.tolist() == [1.0, 1.1, 1.2, 1.3, 1.4]


@pytest.mark.ros
def test_malformed_images_are_skipped_and_the_next_good_one_processed(bridge, peer, caplog):
    send_joints(peer, 40.0, JOINTS, [0.0] * 5)
    assert wait_until(lambda: has_stamp(bridge, 40.0))
    good = np.full((6, 8), 1234, dtype=np.uint16)
    bad = [
        (image_fields(40.0, np.zeros((6, 24), np.uint8), "rgb8"), "'rgb8' is not one of"),
        (image_fields(40.0, np.zeros((5, 8), np.uint16), "16UC1"), "is 8x5, expected 8x6"),
        (image_fields(45.0, good, "16UC1"), "no joint state within 0.05 s of the depth stamp 45.000000"),
    ]
    for fields, message in bad:
        before = bridge.rejected.counts.get("depth image", 0)
        peer("publish", DEPTH_TOPIC, fields=fields)
        assert wait_until(lambda: bridge.rejected.counts.get("depth image", 0) == before + 1), message
        assert message in caplog.text
    assert bridge.wait_frame(0.1) is None
    peer("publish", DEPTH_TOPIC, fields=image_fields(40.01, good, "16UC1"))
    frame = bridge.wait_frame(5.0)
    assert frame is not None and np.array_equal(frame.depth, good)


def frame_result() -> tuple[FrameResult, np.ndarray]:
    labels = np.zeros((6, 8), np.uint8)
    labels[1, 2] = labels[4, 6] = LABEL_OBSTACLE
    labels[3, 3] = LABEL_ROBOT
    depth = np.full((6, 8), 2000, np.uint16)
    depth[4, 6] = 1500
    arms = {
        "left": ArmResult(
            distance=0.12,
            distance_raw=0.1,
            p_robot_camera=np.array([0.0, 0.0, 2.0]),
            p_obstacle_camera=np.array([0.1, 0.0, 2.0]),
            sphere=0,
            obstacle_points=2,
        ),
        "right": ArmResult(),
    }
    result = FrameResult(
        index=0,
        t=50.0,
        labels=labels,
        superpixel_means_camera=np.zeros((2, 3)),
        superpixel_labels=np.zeros(2, np.int8),
        superpixel_sizes=np.zeros(2, np.int64),
        superpixel_obstacle_arms=np.zeros(2, np.uint8),
        sphere_centres_camera=np.array([[0.0, 0.0, 2.0], [0.1, 0.2, 2.1], [0.3, 0.0, 1.9]]),
        sphere_radii=np.array([0.1, 0.0, 0.2]),
        sphere_counts=np.array([30, 0, 25]),
        arms=arms,
        valid_points=48,
        roi_points=3,
        robot_points=1,
    )
    return result, depth


T_BASE_CAMERA = np.array([[0.0, 0.0, 1.0, 0.5], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 1.0], [0, 0, 0, 1]])


def in_base(p_camera) -> np.ndarray:
    return T_BASE_CAMERA[:3, :3] @ np.asarray(p_camera) + T_BASE_CAMERA[:3, 3]


@pytest.mark.ros
def test_results_arrive_at_a_subscriber(bridge, peer):
    topics = {
        "/baxter_guard/markers": "visualization_msgs/MarkerArray",
        "/baxter_guard/obstacles": "sensor_msgs/PointCloud2",
        "/baxter_guard/left/distance": "std_msgs/Float64",
        "/baxter_guard/right/distance": "std_msgs/Float64",
        "/baxter_guard/left/p_obstacle": "geometry_msgs/PointStamped",
        "/baxter_guard/stale": "std_msgs/Bool",
    }
    for topic, type_name in topics.items():
        peer("subscribe", topic, type=type_name)
        assert bridge_publishes_to_peer(topic), topic
    result, depth = frame_result()
    bridge.publish(result, depth, T_BASE_CAMERA)
    bridge.publish_stale(True)

    markers = peer.received("/baxter_guard/markers")[0]["markers"]
    spheres = [m for m in markers if m["ns"] == "spheres"]
    assert [m["action"] for m in spheres] == [Marker.ADD, Marker.DELETE, Marker.ADD]
    assert all(m["type"] == Marker.SPHERE and m["header"]["frame_id"] == "base" for m in spheres)
    for m, c, r in zip(spheres, result.sphere_centres_camera, result.sphere_radii):
        p = m["pose"]["position"]
        np.testing.assert_allclose([p["x"], p["y"], p["z"]], in_base(c), atol=1e-12)
        assert m["scale"]["x"] == pytest.approx(2 * r)
    pairs = {m["ns"]: m for m in markers if m["ns"].startswith("collision/")}
    assert pairs["collision/right"]["action"] == Marker.DELETE
    line = [[p["x"], p["y"], p["z"]] for p in pairs["collision/left"]["points"]]
    np.testing.assert_allclose(line, [in_base([0.0, 0.0, 2.0]), in_base([0.1, 0.0, 2.0])], atol=1e-12)

    cloud = peer.received("/baxter_guard/obstacles")[0]
    assert cloud["header"]["stamp"] == pytest.approx(50.0) and cloud["width"] == 2
    expected = [
        in_base([(2 - 3.5) * 2.0 / 10, (1 - 2.5) * 2.0 / 10, 2.0]),
        in_base([(6 - 3.5) * 1.5 / 10, (4 - 2.5) * 1.5 / 10, 1.5]),
    ]
    np.testing.assert_allclose(cloud["points"], expected, atol=1e-6)

    assert peer.received("/baxter_guard/left/distance")[0]["data"] == pytest.approx(0.12)
    assert np.isnan(peer.received("/baxter_guard/right/distance")[0]["data"])
    p = peer.received("/baxter_guard/left/p_obstacle")[0]["point"]
    np.testing.assert_allclose([p["x"], p["y"], p["z"]], in_base([0.1, 0.0, 2.0]), atol=1e-12)
    assert peer.received("/baxter_guard/stale")[0]["data"] is True


@pytest.mark.ros
def test_joint_commands_arrive_in_velocity_mode(bridge, peer):
    for arm in ARM_JOINTS:
        peer("subscribe", f"/robot/limb/{arm}/joint_command", type="baxter_core_msgs/JointCommand")
        assert bridge_publishes_to_peer(f"/robot/limb/{arm}/joint_command"), arm
    assert bridge.command("left", ARM_JOINTS["left"], [0.25, -0.5])
    command = peer.received("/robot/limb/left/joint_command")[0]
    assert command == {"mode": 2, "command": [0.25, -0.5], "names": ARM_JOINTS["left"]}
    assert bridge.stop_all()
    for arm, names in ARM_JOINTS.items():
        assert peer.received(f"/robot/limb/{arm}/joint_command")[0] == {
            "mode": 2,
            "command": [0.0, 0.0],
            "names": names,
        }
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        bridge.command("left", ARM_JOINTS["left"], [0.1])
    with pytest.raises(ValueError, match="unknown arm 'middle'"):
        bridge.command("middle", ["a"], [0.0])


@pytest.mark.ros
def test_commanding_is_off_by_default(bridge):
    quiet = RosBridge(JOINTS, CAMERA)
    try:
        assert not quiet.command("left", ARM_JOINTS["left"], [0.1, 0.1])
        assert not quiet.stop_all()
    finally:
        quiet.close()
