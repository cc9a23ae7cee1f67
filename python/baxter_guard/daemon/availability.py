"""Which frame sources work on this machine, and why the others do not (`baxter-guard sources`)."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class SourceStatus:
    """One frame source: `available` if `baxter-guard run --source NAME` can stream now; `detail`
    says what was found or what is missing; `sensors` the sensors it serves."""

    name: str
    available: bool
    detail: str
    sensors: str

    def to_json(self) -> dict:
        return asdict(self)


def openni2_status() -> SourceStatus:
    from .. import _core

    sensors = "PrimeSense Carmine, Asus Xtion (PS1080 driver); .oni recordings"
    try:
        uris = _core.openni2_device_uris()
    except _core.DeviceError as e:
        return SourceStatus("openni2", False, str(e), sensors)
    if not uris:
        return SourceStatus(
            "openni2",
            False,
            "no OpenNI2 device attached (.oni files still play with --uri FILE.oni; "
            "a Kinect v1 needs --source freenect)",
            sensors,
        )
    return SourceStatus("openni2", True, f"{len(uris)} device(s): {', '.join(uris)}", sensors)


def freenect_status() -> SourceStatus:
    from .. import _core

    sensors = "Microsoft Kinect v1 (Xbox 360, 1414/1473), the paper's sensor"
    dump = _core.fakenect_path()
    if dump:
        return SourceStatus("freenect", True, f"fakenect replaying {dump} (use --freenect-depth raw)", sensors)
    try:
        count = _core.freenect_device_count()
    except _core.DeviceError as e:
        return SourceStatus("freenect", False, str(e), sensors)
    if count == 0:
        return SourceStatus(
            "freenect", False, "no Kinect v1 on USB (plugged in, and powered by its own mains adapter?)", sensors
        )
    return SourceStatus("freenect", True, f"{count} Kinect v1 on USB (--device-index 0..{count - 1})", sensors)


def ros_status() -> SourceStatus:
    sensors = "any depth camera whose driver publishes sensor_msgs/Image (16UC1 or 32FC1)"
    try:
        from ..ros import MasterUriError, master_online, master_uri
    except ImportError as e:
        return SourceStatus("ros", False, f"rospy is not importable ({e}); install Debian's python3-rospy", sensors)
    try:
        uri = master_uri()
    except MasterUriError as e:
        return SourceStatus("ros", False, str(e), sensors)
    if not master_online():
        return SourceStatus("ros", False, f"no ROS master at {uri} (start roscore or set ROS_MASTER_URI)", sensors)
    return SourceStatus("ros", True, f"ROS master at {uri} (ROS_IP={os.environ.get('ROS_IP', 'unset')})", sensors)


def source_statuses() -> list[SourceStatus]:
    """openni2, freenect and ros, in the order `--source` lists them."""
    return [openni2_status(), freenect_status(), ros_status()]
