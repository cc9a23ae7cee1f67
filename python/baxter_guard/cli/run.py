"""`baxter-guard run`: the daemon on the robot PC: depth from OpenNI2, libfreenect or a ROS topic,
Baxter's joint states over ROS 1, results (and with --command joint velocities) out over ROS 1."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from baxter_guard.cli.app import app, fail
from baxter_guard.cli.live import (
    SOURCE_HELP,
    DeviceIndexOption,
    FrameSourceName,
    FreenectDepthName,
    FreenectDepthOption,
    connect_live,
    load_live_setup,
)
from baxter_guard.cli.overwrite import OverwriteOption
from baxter_guard.io.outputs import OutputRefused, check_output, claim_directory


@app.command("run")
def run_command(
    config: Annotated[Path, typer.Option("--config", "-c", help="TOML or YAML configuration file.")] = None,
    source: Annotated[FrameSourceName, typer.Option(help=SOURCE_HELP)] = FrameSourceName.openni2,
    depth_topic: Annotated[
        str, typer.Option(help="sensor_msgs/Image topic (16UC1 or 32FC1) for --source ros.")
    ] = "/camera/depth/image_raw",
    uri: Annotated[
        str, typer.Option(help="OpenNI2 device URI or .oni file for --source openni2; '' = any device.")
    ] = "",
    device_index: DeviceIndexOption = 0,
    freenect_depth: FreenectDepthOption = FreenectDepthName.mm,
    calibration: Annotated[Path, typer.Option(help="T_camera_base from `baxter-guard calibrate`.")] = Path(
        "calibration.json"
    ),
    command: Annotated[
        bool,
        typer.Option(
            "--command", help="Send the avoidance joint velocities to /robot/limb/<arm>/joint_command (off by default)."
        ),
    ] = False,
    output: Annotated[
        Path,
        typer.Option(
            "--output",
            "-o",
            help="Append per-frame results to DIR/results.jsonl "
            "(DIR/config.toml: the effective configuration); a DIR holding other files "
            "only with --overwrite.",
            metavar="DIR",
        ),
    ] = None,
    json_logs: Annotated[bool, typer.Option("--json-logs", help="Log JSON lines instead of text.")] = False,
    ignore_joint: Annotated[
        list[str],
        typer.Option(help="A joint-state name to ignore (repeatable); the URDF's fixed joints are ignored anyway."),
    ] = None,
    metrics_interval: Annotated[float, typer.Option(help="Seconds between metrics lines.", min=0.05)] = 1.0,
    rate: Annotated[float, typer.Option(help="Frame rate the controllers integrate at, Hz.", min=1.0)] = 30.0,
    overwrite: OverwriteOption = False,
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
    from baxter_guard.io.results import CONFIG_FILE, RESULTS_FILE

    inputs = (config, calibration)
    if output is not None:
        try:
            check_output(output, "run", overwrite=overwrite, inputs=inputs)
        except OutputRefused as e:
            raise fail(str(e)) from None
    effective, robot, T_camera_base, device = load_live_setup(
        config, calibration, source, uri, device_index, freenect_depth
    )
    try:
        guard = Guard(effective, robot, T_camera_base=T_camera_base)
        controllers = arm_controllers(robot, effective.avoidance, 1.0 / rate) if command else None
    except ValueError as e:
        raise fail(str(e)) from None
    arm_joints = {arm: c.joint_names for arm, c in (controllers or {}).items()}
    bridge, frames = connect_live(
        effective, robot, source, depth_topic, device, ignore_joint, json_logs, command, arm_joints
    )
    daemon = Daemon(effective, bridge, guard, controllers, frames, command, output, metrics_interval_s=metrics_interval)
    try:
        if output is not None:
            claim_directory(output, "run", (CONFIG_FILE, RESULTS_FILE), overwrite=overwrite, inputs=inputs)
        daemon.run()
    except (_core.DeviceError, OutputRefused) as e:
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"{e.filename or output}: {e.strerror or e}") from None
    finally:
        bridge.close()
        from baxter_guard.ros import shutdown_node

        shutdown_node("baxter-guard run stopped")
