"""The libfreenect path end to end under Debian's fakenect: a simulated recording becomes a dump
(`baxter-guard fakenect-dump`), `baxter-guard record --source freenect` runs on it through the
real libfreenect interface, and what arrives matches the recording within the raw conversion's
quantisation; the guard's results on it match those on the recording."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from baxter_guard import _core
from baxter_guard.config import CameraConfig, config_from_dict
from baxter_guard.evaluation.replay import iter_results, recording_guard
from baxter_guard.io.fakenect_dump import INDEX_FILE, write_dump
from baxter_guard.io.recording import Recording, RecordingError, RecordingMeta, RecordingWriter
from conftest import URDF_DIR
from scenes import T_CAMERA_BASE, joints, rendered
from test_cli import run as run_cli
from test_daemon import DaemonProcess, take, write_inputs
from test_ros_bridge import Peer, ros_env, send_joints  # noqa: F401  (ros_env is a fixture)

pytestmark = [
    pytest.mark.fakenect,
    pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning"),
    pytest.mark.skipif(shutil.which("fakenect") is None, reason="needs Debian's libfreenect-bin"),
]

KINECT = CameraConfig()  # 640x480, the only size a Kinect v1 dump has
GAPS_M = (0.25, 0.18, 0.12, 0.08, 0.05, 0.03)
A, B = 3.3309495161, 0.0030711016  # the raw model, restated: 1/z = A - B raw
ROBOT = {"name": "test_dual_arm", "urdf": URDF_DIR / "test_dual_arm.urdf"}


@pytest.fixture(scope="module")
def recording(test_robot, tmp_path_factory) -> Recording:
    """The analytic scene at Kinect resolution, the obstacle closing in on the left arm, at 10 Hz."""
    root = tmp_path_factory.mktemp("fakenect")
    meta = RecordingMeta(
        width=KINECT.width,
        height=KINECT.height,
        fx=KINECT.fx,
        fy=KINECT.fy,
        cx=KINECT.cx,
        cy=KINECT.cy,
        depth_unit_m=0.001,
        T_camera_base=T_CAMERA_BASE,
        joint_names=test_robot.joint_names,
        robot="test_dual_arm",
    )
    with RecordingWriter(root / "recording", meta) as writer:
        for i, gap in enumerate(GAPS_M):
            writer.add(200.0 + 0.1 * i, rendered(test_robot, KINECT, gap_m=gap)[2].depth, joints(test_robot))
    return Recording.open(root / "recording")


def independent_raw(depth_mm: np.ndarray) -> np.ndarray:
    """The nearest raw value by the model's formula, 2047 where the sensor has no reading."""
    z = depth_mm.astype(np.float64) / 1000.0
    with np.errstate(divide="ignore"):
        raw = np.round((A - 1.0 / z) / B)
    ok = (depth_mm > 0) & (z <= 10.0) & (raw >= 0) & (raw < 2047)
    return np.where(ok, raw, 2047).astype(np.uint16)


def test_dump_is_what_fakenect_record_writes(recording, tmp_path):
    summary = write_dump(recording, tmp_path / "dump")
    names = (tmp_path / "dump" / INDEX_FILE).read_text().splitlines()
    assert names == [f"d-{200.0 + 0.1 * i:f}-{i}.pgm" for i in range(len(GAPS_M))]
    header = b"P5 640 480 65535\n"
    for name, frame in zip(names, recording):
        data = (tmp_path / "dump" / name).read_bytes()
        assert data.startswith(header) and len(data) == len(header) + 640 * 480 * 2
        raw = np.frombuffer(data[len(header) :], "=u2").reshape(480, 640)
        assert np.array_equal(raw, independent_raw(frame.depth))
    assert summary.frames == len(GAPS_M) and summary.lost_pixels == 0
    depth_m = recording.frame(0).depth[recording.frame(0).depth > 0] / 1000.0
    assert summary.max_quantisation_m <= 0.5 * B * depth_m.max() ** 2 + 0.0005  # half a raw step, plus the mm


def test_out_of_range_depth_is_no_reading():
    depth_mm = np.array([[0, 250, 299, 301, 800, 4000, 9999, 10001, 65535]], np.uint16)
    raw = _core.kinect_raw_from_depth_m(depth_mm / 1000.0)
    assert np.array_equal(raw, independent_raw(depth_mm))
    assert raw[0].tolist()[:3] == [2047, 2047, 2047] and raw[0, -2:].tolist() == [2047, 2047]
    back = _core.kinect_depth_mm_from_raw(raw)
    assert back[0, 0] == 0 and abs(int(back[0, 4]) - 800) <= 2


def test_a_recording_of_another_size_is_refused(test_robot, tmp_path):
    small = CameraConfig(width=160, height=120, fx=131.25, fy=131.25, cx=79.5, cy=59.5)
    meta = RecordingMeta(
        width=160,
        height=120,
        fx=small.fx,
        fy=small.fy,
        cx=small.cx,
        cy=small.cy,
        depth_unit_m=0.001,
        T_camera_base=T_CAMERA_BASE,
        joint_names=test_robot.joint_names,
        robot="test_dual_arm",
    )
    with RecordingWriter(tmp_path / "small", meta) as writer:
        writer.add(0.0, rendered(test_robot, small)[2].depth, joints(test_robot))
    with pytest.raises(RecordingError, match="a Kinect v1 dump is 640x480, the recording is 160x120"):
        write_dump(Recording.open(tmp_path / "small"), tmp_path / "dump")
    done = run_cli("fakenect-dump", str(tmp_path / "small"), "-o", str(tmp_path / "dump"))
    assert done.returncode == 2 and "a Kinect v1 dump is 640x480" in " ".join(done.stderr.split())
    assert not (tmp_path / "dump").exists()


def fakenect_env(env: dict, dump) -> dict:
    """What the `fakenect` wrapper script sets, for a child that must get our signals itself (the
    script does not forward them): FAKENECT_PATH, and fakenect's libfreenect first on the path."""
    with open("/proc/self/maps") as maps:  # the real libfreenect this process has loaded via _core
        real = next(line.split()[-1] for line in maps if "/libfreenect.so" in line)
    fake_dir = str(Path(real).parent / "fakenect")
    assert (Path(fake_dir) / Path(real).name).exists(), f"no fakenect library beside {real}"
    return {**env, "FAKENECT_PATH": str(dump), "LD_LIBRARY_PATH": fake_dir}


def lost(record: dict) -> bool:
    return record.get("source", {}).get("state") == "lost"


@pytest.mark.ros
def test_record_through_libfreenect_under_fakenect(ros_env, recording, test_robot, tmp_path):
    done = run_cli("fakenect-dump", str(recording.directory), "-o", str(tmp_path / "dump"))
    assert done.returncode == 0, done.stderr
    assert "6 frames to" in done.stdout and "0 of" in done.stdout
    args = write_inputs(tmp_path, ROBOT, KINECT, T_CAMERA_BASE)
    recorder = DaemonProcess(
        ["--source", "freenect", "--freenect-depth", "raw", "-o", str(tmp_path / "again"), *args],
        fakenect_env(ros_env, tmp_path / "dump"),
        command="record",
    )
    peer = Peer(ros_env)
    q = joints(test_robot)
    try:
        peer("advertise", "/robot/joint_states", type="sensor_msgs/JointState")
        deadline = time.monotonic() + 30
        while recorder.find(lost) is None:  # joint states until the dump has been replayed
            assert recorder.process.poll() is None, recorder.other[-20:]
            assert time.monotonic() < deadline, recorder.records[-5:]
            send_joints(peer, time.time(), test_robot.joint_names, q)
            time.sleep(0.02)
    finally:
        peer.close()
        recorder.process.send_signal(signal.SIGINT)
        code = recorder.stop()
    assert code == 0, recorder.other[-20:]
    assert recorder.find(lambda r: r.get("source", {}).get("state") == "streaming") is not None

    again = Recording.open(tmp_path / "again")
    assert len(again) == len(GAPS_M), "fakenect paces at 10 Hz: no frame may be dropped or rejected"
    for original, arrived in zip(recording, again):
        # exactly the raw model's round trip, hence within half a raw step (+ the mm) of the original
        expected = _core.kinect_depth_mm_from_raw(independent_raw(original.depth))
        assert np.array_equal(arrived.depth, expected)
        valid = original.depth > 0
        z = original.depth[valid] / 1000.0
        assert np.all(np.abs(arrived.depth[valid] / 1000.0 - z) <= 0.5 * B * z**2 + 0.0005)
        np.testing.assert_allclose(arrived.joints, q, atol=1e-9)

    config = config_from_dict({"robot": {key: str(value) for key, value in ROBOT.items()}})
    on_recording = [r for _, r in iter_results(recording, recording_guard(recording, config))]
    on_arrived = [r for _, r in iter_results(again, recording_guard(again, config))]
    for i, (expected, got) in enumerate(zip(on_recording, on_arrived)):
        for arm in ("left", "right"):
            d_expected, d_got = expected.arms[arm].distance, got.arms[arm].distance
            assert (d_expected is None) == (d_got is None), (i, arm, d_expected, d_got)
            if d_expected is not None:  # half a raw step at the scene's 2.5 m is 10 mm
                assert abs(d_got - d_expected) <= 0.01, (i, arm, d_expected, d_got)
    assert any(r.arms["left"].distance is not None for r in on_arrived), "the obstacle was never seen"


@pytest.mark.ros
def test_no_kinect_is_a_clear_error(ros_env, tmp_path):
    if _core.freenect_device_count() > 0:
        pytest.skip("a Kinect is attached")
    args = write_inputs(tmp_path, ROBOT, KINECT, T_CAMERA_BASE)
    done = run_cli("run", *args, "--source", "freenect", "--device-index", "0")
    assert done.returncode == 2, done.stderr[-2000:]
    assert "Kinect v1 #0 (libfreenect): no Kinect found on USB" in " ".join(done.stderr.split())


def test_freenect_needs_the_kinect_size(tmp_path):
    args = write_inputs(
        tmp_path, ROBOT, CameraConfig(width=320, height=240, fx=262.5, fy=262.5, cx=159.5, cy=119.5), T_CAMERA_BASE
    )
    done = run_cli("record", "-o", str(tmp_path / "rec"), *args, "--source", "freenect")
    assert done.returncode == 2
    assert "--source freenect delivers 640x480 at 30 fps; the configuration's camera is 320x240" in " ".join(
        done.stderr.split()
    )


@pytest.mark.ros
def test_daemon_under_fakenect_matches_replay(ros_env, recording, test_robot, tmp_path):
    """`baxter-guard run --source freenect` on the dump: results.jsonl and the published distances of
    the recording's frames match the guard on the recording itself. The dump leads in with 0.5 s
    of the first frame, so that the joint states flow before the recording's frames; lead-in frames
    that came before the first joint state are rejected, hence the comparison from the end."""
    meta = recording.meta
    with RecordingWriter(tmp_path / "lead_in", meta) as writer:
        first = recording.frame(0)
        for i in range(5):
            writer.add(first.t - 0.5 + 0.1 * i, first.depth, first.joints)
        for frame in recording:
            writer.add(frame.t, frame.depth, frame.joints)
    lead_in = Recording.open(tmp_path / "lead_in")
    write_dump(lead_in, tmp_path / "dump")
    args = write_inputs(tmp_path, ROBOT, KINECT, T_CAMERA_BASE)
    daemon = DaemonProcess(
        ["--source", "freenect", "--freenect-depth", "raw", "-o", str(tmp_path / "out"), *args],
        fakenect_env(ros_env, tmp_path / "dump"),
    )
    peer = Peer(ros_env)
    q = joints(test_robot)
    try:
        peer("advertise", "/robot/joint_states", type="sensor_msgs/JointState")
        peer("subscribe", "/baxter_guard/left/distance", type="std_msgs/Float64")
        deadline = time.monotonic() + 30
        while daemon.find(lost) is None:
            assert daemon.process.poll() is None, daemon.other[-20:]
            assert time.monotonic() < deadline, daemon.records[-5:]
            send_joints(peer, time.time(), test_robot.joint_names, q)
            time.sleep(0.02)
        published = [m["data"] for m in take(peer, "/baxter_guard/left/distance", 10**6, 0.5)]
    finally:
        peer.close()
        code = daemon.stop()
    assert code == 0, daemon.other[-20:]

    lines = [json.loads(line) for line in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    assert len(lines) >= len(GAPS_M), f"only {len(lines)} frames processed"
    # the frames the daemon processed, in order (the superpixels and the sphere model carry over from
    # frame to frame), without the conversion
    config = config_from_dict({"robot": {key: str(value) for key, value in ROBOT.items()}})
    guard = recording_guard(lead_in, config)
    processed = list(lead_in)[-len(lines) :]
    expected = [guard.step(f.depth, lead_in.meta.joints_for(guard.joint_names, f.joints), f.t) for f in processed]
    for i, (line, result) in enumerate(zip(lines, expected)):
        got, want = line["arms"]["left"]["distance_raw"], result.arms["left"].distance_raw
        assert (got is None) == (want is None), (i, got, want)
        if want is not None:
            assert abs(got - want) <= 0.01, (i, got, want)
    assert len(published) == len(lines)
    tail = published[-len(GAPS_M) :]
    for p, line in zip(tail, lines[-len(GAPS_M) :]):
        d = line["arms"]["left"]["distance"]
        assert (np.isnan(p) and d is None) or p == pytest.approx(d, abs=1e-9)


def source_statuses(env: dict) -> dict[str, dict]:
    """`baxter-guard sources --json` under `env`, by source name."""
    done = subprocess.run(
        [sys.executable, "-c", "from baxter_guard.cli import main; main()", "sources", "--json"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return {s["name"]: s for s in json.loads(done.stdout)}


@pytest.fixture(scope="module")
def sources_here(ros_env) -> dict[str, dict]:
    return source_statuses(ros_env)


@pytest.mark.ros
def test_sources_names_the_absent_sensors(sources_here):
    """Without a sensor attached, `sources` says which one is missing."""
    attached = [
        name
        for name, count in (
            ("a Kinect v1", _core.freenect_device_count()),
            ("an OpenNI2 device", len(_core.openni2_device_uris())),
        )
        if count
    ]
    if attached:
        pytest.skip(f"{' and '.join(attached)} attached: the no-device messages cannot be checked")
    assert not sources_here["freenect"]["available"] and "no Kinect v1 on USB" in sources_here["freenect"]["detail"]
    assert (
        not sources_here["openni2"]["available"] and "no OpenNI2 device attached" in sources_here["openni2"]["detail"]
    )


@pytest.mark.ros
def test_sources_says_what_works_here(ros_env, sources_here, tmp_path):
    """`baxter-guard sources --json`: fakenect stands in for a Kinect; the test's ROS master is
    found, an absent one is named."""
    assert list(sources_here) == ["openni2", "freenect", "ros"]
    assert sources_here["ros"]["available"] and ros_env["ROS_MASTER_URI"] in sources_here["ros"]["detail"]

    (tmp_path / "dump").mkdir()
    faked = source_statuses({**fakenect_env(ros_env, tmp_path / "dump"), "ROS_MASTER_URI": "http://127.0.0.1:9"})
    assert faked["freenect"]["available"] and f"fakenect replaying {tmp_path / 'dump'}" in faked["freenect"]["detail"]
    assert not faked["ros"]["available"] and "no ROS master at http://127.0.0.1:9" in faked["ros"]["detail"]
