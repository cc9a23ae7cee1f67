"""The OpenNI2 source binding (no sensor on the test machine) and the latest-frame buffer behind it."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from baxter_guard import _core

NO_DEVICE = "no devices connected (is the sensor plugged in? for a Kinect v1 use --source freenect)"


def _no_device_attached() -> bool:
    try:
        probe = _core.OpenNI2Source("")
        probe.start()
    except _core.DeviceError:
        return True
    probe.stop()
    return False


needs_no_device = pytest.mark.skipif(not _no_device_attached(), reason="an OpenNI2 device is attached")


@needs_no_device
def test_no_device_raises_a_clear_error_naming_the_uri():
    states = []
    source = _core.OpenNI2Source("", on_state=lambda state, reason: states.append((str(state), reason)))
    with pytest.raises(RuntimeError) as error:
        source.start()
    assert isinstance(error.value, _core.DeviceError)
    assert str(error.value) == f"OpenNI2 device '': {NO_DEVICE}"
    assert source.state == _core.SourceState.STOPPED
    assert [s for s, _ in states] == ["connecting", "stopped"]
    assert (source.received, source.dropped, source.reconnects) == (0, 0, 0)


def test_missing_oni_file_names_the_path(tmp_path):
    path = str(tmp_path / "missing.oni")
    with pytest.raises(_core.DeviceError, match=f"^OpenNI2 device '{path}': no such .oni file$"):
        _core.OpenNI2Source(path).start()


def test_unreadable_oni_file_names_the_path_and_the_reason(tmp_path):
    path = tmp_path / "corrupt.oni"
    path.write_bytes(b"not a recording" * 100)
    with pytest.raises(_core.DeviceError, match=f"^OpenNI2 device '{path}': .*Couldn't open device"):
        _core.OpenNI2Source(str(path)).start()


def test_unsupported_depth_mode_is_rejected():
    options = _core.OpenNI2Options()
    options.fps = 90
    with pytest.raises(ValueError, match="not supported"):
        _core.OpenNI2Source("", options)


def test_wait_without_frames_times_out_and_releases_the_gil():
    source = _core.OpenNI2Source("#1")
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    thread = threading.Thread(target=ticker)
    thread.start()
    start = time.monotonic()
    try:
        assert source.wait(0.5) is None
    finally:
        stop.set()
        thread.join()
    assert time.monotonic() - start >= 0.45
    during = [t for t in ticks if start + 0.05 < t < start + 0.45]
    assert len(during) >= 10, "another Python thread did not run while wait() blocked"


def test_latest_frame_buffer_latest_wins_and_counts_drops():
    buffer = _core.LatestFrameBuffer()
    assert buffer.wait(0.0) is None
    for i in range(1, 4):
        buffer.push(np.full((4, 5), i, dtype=np.uint16), t=float(i))
    depth, t, seq = buffer.wait(0.0)
    assert depth.shape == (4, 5) and depth.dtype == np.uint16
    assert (depth == 3).all() and t == 3.0 and seq == 3
    assert (buffer.received, buffer.dropped) == (3, 2)
    assert buffer.wait(0.0) is None


def test_latest_frame_buffer_rejects_a_wrong_dtype():
    with pytest.raises(ValueError, match=r"depth: expected \(N, N\) uint16, got \(4, 5\) float32"):
        _core.LatestFrameBuffer().push(np.zeros((4, 5), dtype=np.float32), t=0.0)


def test_latest_frame_buffer_wait_wakes_on_a_push_from_another_thread():
    buffer = _core.LatestFrameBuffer()
    pusher = threading.Timer(0.05, lambda: buffer.push(np.ones((2, 2), dtype=np.uint16), t=1.0))
    pusher.start()
    frame = buffer.wait(5.0)
    pusher.join()
    assert frame is not None and frame[2] == 1
