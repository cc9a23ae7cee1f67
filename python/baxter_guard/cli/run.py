"""`baxter-guard run`: the daemon on the robot PC (issue 6): depth from OpenNI2 or a ROS topic,
Baxter's joint states over ROS 1, results (and with --command joint velocities) out over ROS 1."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from baxter_guard.cli.app import app, fail
from baxter_guard.config import ConfigError, load_config
from baxter_guard.robot import RobotFilesError


class FrameSourceName(str, Enum):
    ros = "ros"
    openni2 = "openni2"
    freenect = "freenect"


class FreenectDepthName(str, Enum):
    mm = "mm"
    raw = "raw"


SOURCE_HELP = ("Where depth frames come from: openni2 (PrimeSense/Xtion, .oni files), freenect (Kinect v1 through "
               "libfreenect), ros (a sensor_msgs/Image topic). `baxter-guard sources` shows what works here.")
DeviceIndexOption = Annotated[int, typer.Option(min=0, help="libfreenect device index for --source freenect.")]
FreenectDepthOption = Annotated[FreenectDepthName, typer.Option(
    help="--source freenect depth: mm (libfreenect converts with the Kinect's factory calibration) or raw (11-bit, "
         "converted by the nominal Kinect model; the only mode fakenect replays).")]
FREENECT_SIZE = (640, 480)
DEVICE_LABELS = {FrameSourceName.openni2: "OpenNI2", FrameSourceName.freenect: "libfreenect"}


def urdf_joint_names(urdf: Path) -> list[str]:
    """Every joint the URDF names (fixed ones included): names a joint state may carry."""
    return [j.get("name") for j in ET.parse(urdf).getroot().iter("joint")]


def log_source_state(label: str):
    """An on_state callback logging a device source's state changes (lost: warning)."""
    import logging

    from baxter_guard import _core

    source_log = logging.getLogger("baxter_guard.source")

    def on_state(state, reason: str) -> None:
        level = logging.WARNING if state == _core.SourceState.LOST else logging.INFO
        source_log.log(level, "%s source %s: %s", label, state, reason, extra={"source": {"state": str(state)}})

    return on_state


def open_device(source: FrameSourceName, camera, uri: str, device_index: int, freenect_depth: FreenectDepthName):
    """The unopened `_core` device source for --source openni2/freenect (None for ros), logging its
    state changes; ValueError for a depth mode the device lacks."""
    from baxter_guard import _core

    if source is FrameSourceName.openni2:
        options = _core.OpenNI2Options()
        options.width, options.height, options.fps = camera.width, camera.height, camera.fps
        return _core.OpenNI2Source(uri, options, log_source_state(DEVICE_LABELS[source]))
    if source is FrameSourceName.freenect:
        if (camera.width, camera.height) != FREENECT_SIZE or camera.fps != 30:
            raise ValueError(f"--source freenect delivers 640x480 at 30 fps; the configuration's camera is "
                             f"{camera.width}x{camera.height} at {camera.fps} fps (camera.width/height/fps)")
        options = _core.FreenectOptions()
        options.device_index = device_index
        options.depth = _core.FreenectDepth.RAW if freenect_depth is FreenectDepthName.raw else _core.FreenectDepth.MM
        return _core.FreenectSource(options, log_source_state(DEVICE_LABELS[source]))
    return None



def load_live_setup(config: Path | None, calibration: Path, source: FrameSourceName, uri: str, device_index: int = 0,
                    freenect_depth: FreenectDepthName = FreenectDepthName.mm):
    """The effective configuration, the robot, T_camera_base and (for a device source) the
    unopened device, or a CLI error naming what is wrong."""
    from baxter_guard.calibration import CalibrationError, load_calibration
    from baxter_guard.robot import load_robot

    try:
        effective = load_config(config)
    except ConfigError as e:
        raise fail(str(e)) from None
    if not calibration.is_file():
        raise fail(f"calibration file {calibration} not found (write one with `baxter-guard calibrate PAIRS.csv -o "
                   f"{calibration}` or pass --calibration)")
    try:
        T_camera_base = load_calibration(calibration).T_camera_base
        robot = load_robot(effective.robot, effective.skeleton.spacing_m)
        device = open_device(source, effective.camera, uri, device_index, freenect_depth)
    except (CalibrationError, RobotFilesError, ValueError) as e:
        raise fail(str(e)) from None
    return effective, robot, T_camera_base, device


def connect_live(effective, robot, source: FrameSourceName, depth_topic: str, device, ignore_joint, json_logs: bool,
                 command: bool = False, arm_joints: dict | None = None):
    """The ROS node, bridge and frame source of a live run; a CLI error without a ROS master."""
    import rosgraph

    from baxter_guard.daemon.logs import configure_logging
    from baxter_guard.daemon.sources import DeviceFrames, RosFrames
    from baxter_guard.ros import RosBridge, init_node

    ignored = set(ignore_joint or ()) | (set(urdf_joint_names(robot.urdf_path)) - set(robot.joint_names))
    if not rosgraph.is_master_online():
        raise fail(f"no ROS master at {rosgraph.get_master_uri()} (start roscore or set ROS_MASTER_URI)")
    init_node()
    configure_logging(json_logs)  # after rospy's own logging set-up
    bridge = RosBridge(robot.joint_names, effective.camera, depth_topic=depth_topic if source is FrameSourceName.ros else None,
                       ignored_joints=sorted(ignored), command=command, arm_joints=arm_joints or {})
    return bridge, (RosFrames(bridge) if device is None else DeviceFrames(device, bridge, DEVICE_LABELS[source]))


@app.command("run")
def run_command(
    config: Annotated[Path, typer.Option("--config", "-c", help="TOML or YAML configuration file.")] = None,
    source: Annotated[FrameSourceName, typer.Option(help=SOURCE_HELP)] = FrameSourceName.openni2,
    depth_topic: Annotated[str, typer.Option(help="sensor_msgs/Image topic (16UC1 or 32FC1) for --source ros.")]
        = "/camera/depth/image_raw",
    uri: Annotated[str, typer.Option(help="OpenNI2 device URI or .oni file for --source openni2; '' = any device.")] = "",
    device_index: DeviceIndexOption = 0,
    freenect_depth: FreenectDepthOption = FreenectDepthName.mm,
    calibration: Annotated[Path, typer.Option(help="T_camera_base from `baxter-guard calibrate`.")] = Path("calibration.json"),
    command: Annotated[bool, typer.Option("--command", help="Send the avoidance joint velocities to "
                                          "/robot/limb/<arm>/joint_command (off by default).")] = False,
    output: Annotated[Path, typer.Option("--output", "-o", help="Append per-frame results to DIR/results.jsonl.",
                                         metavar="DIR")] = None,
    json_logs: Annotated[bool, typer.Option("--json-logs", help="Log JSON lines instead of text.")] = False,
    ignore_joint: Annotated[list[str], typer.Option(help="A joint-state name to ignore (repeatable); the URDF's "
                                                    "fixed joints are ignored anyway.")] = None,
    metrics_interval: Annotated[float, typer.Option(help="Seconds between metrics lines.", min=0.05)] = 1.0,
    rate: Annotated[float, typer.Option(help="Frame rate the controllers integrate at, Hz.", min=1.0)] = 30.0,
) -> None:
    """Run the guard on live inputs until SIGINT/SIGTERM: per arm distance, collision points,
    sphere markers and obstacle points under /baxter_guard/, a stale flag from the watchdog (joint
    states older than 100 ms, perception > 2 frames behind, frame source lost), a metrics line a second.

    Example:

        baxter-guard run --config guard.toml --calibration calibration.json --source openni2 --command -o runs/today

        baxter-guard run --config guard.toml --source freenect --device-index 0   # a Kinect v1
    """
    from baxter_guard import _core
    from baxter_guard.control.arms import arm_controllers
    from baxter_guard.daemon.loop import Daemon
    from baxter_guard.guard import Guard

    effective, robot, T_camera_base, device = load_live_setup(config, calibration, source, uri, device_index, freenect_depth)
    try:
        guard = Guard(effective, robot, T_camera_base=T_camera_base)
        controllers = arm_controllers(robot, effective.avoidance, 1.0 / rate) if command else None
    except ValueError as e:
        raise fail(str(e)) from None
    arm_joints = {arm: c.joint_names for arm, c in (controllers or {}).items()}
    bridge, frames = connect_live(effective, robot, source, depth_topic, device, ignore_joint, json_logs, command, arm_joints)
    daemon = Daemon(effective, bridge, guard, controllers, frames, command, output, metrics_interval_s=metrics_interval)
    try:
        daemon.run()
    except _core.DeviceError as e:
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"{e.filename or output}: {e.strerror or e}") from None
    finally:
        bridge.close()
        import rospy
        rospy.signal_shutdown("baxter-guard run stopped")
