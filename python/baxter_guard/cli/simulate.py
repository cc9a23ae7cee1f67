"""`baxter-guard simulate`: render a scripted scene of the real Baxter meshes through the Kinect v1
model into a recording with ground truth (docs/formats.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.overwrite import OverwriteOption
from baxter_guard.config import ConfigError, load_config
from baxter_guard.io.outputs import OutputRefused, check_output


def scene_table() -> Table:
    from baxter_guard.sim.scenes import SCENES

    table = Table(title="scenes")
    table.add_column("name")
    table.add_column("frames", justify="right")
    table.add_column("what happens")
    for name, cls in SCENES.items():
        table.add_row(name, str(cls.default_frames), cls.description)
    return table


def frame_progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )


@app.command("simulate")
def simulate_command(
    scene: Annotated[Optional[str], typer.Argument(help="Scene name (see --list).", show_default=False)] = None,
    output: Annotated[Optional[Path], typer.Option("--output", "-o", help="Recording directory to write.")] = None,
    frames: Annotated[
        Optional[int], typer.Option("--frames", "-n", min=1, help="Frames (default: the scene's own).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the scene's free parameters and, apart, of the sensor noise.")] = 0,
    nominal: Annotated[
        bool, typer.Option("--nominal", help="The scene's nominal free parameters (the seed draws only the noise).")
    ] = False,
    ideal: Annotated[bool, typer.Option("--ideal", help="No noise, quantisation, shadows or holes.")] = False,
    overwrite: OverwriteOption = False,
    list_scenes: Annotated[bool, typer.Option("--list", help="List the scenes and exit.")] = False,
    config: Annotated[
        Optional[Path], typer.Option("--config", "-c", help="TOML or YAML configuration (camera, robot).")
    ] = None,
) -> None:
    """Render SCENE at 30 Hz with the Kinect v1 model into a recording with ground truth.

    Example:

        baxter-guard simulate hand_approach_forearm -o rec/hand_approach_forearm --frames 150 --seed 1

    The seed places the scene (gaps, directions, timing within each scene's ranges; --nominal keeps
    them nominal) and, independently, draws the noise; both are in the recording's scene.json.
    An existing DIR (other than an empty folder) is replaced only with --overwrite.
    """
    if list_scenes:
        console.print(scene_table())
        return
    from baxter_guard.io.recording import RecordingError
    from baxter_guard.robot import load_robot
    from baxter_guard.sim.kinect import KinectModel
    from baxter_guard.sim.scenes import SCENES
    from baxter_guard.sim.simulate import SCENE_FILE, simulate
    from baxter_guard.sim.world import World

    if scene is None or output is None:
        raise fail("give a SCENE and --output DIR (or --list to see the scenes)")
    if scene not in SCENES:
        raise fail(f"unknown scene '{scene}'; known scenes: {', '.join(SCENES)}")
    try:
        check_output(output, "simulate", overwrite=overwrite, inputs=(config,))
        effective = load_config(config)
    except (OutputRefused, ConfigError) as e:
        raise fail(str(e)) from None
    robot = load_robot(effective.robot, effective.skeleton.spacing_m)
    with console.status("loading the robot meshes ..."):
        world = World.create(robot)
    kinect = KinectModel.ideal() if ideal else KinectModel()
    try:
        with frame_progress() as bar:
            task = bar.add_task(scene, total=frames or SCENES[scene].default_frames)
            simulate(
                world,
                scene,
                output,
                effective.camera,
                frames,
                seed,
                kinect,
                overwrite,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
                nominal=nominal,
            )
    except (RecordingError, ValueError, FileExistsError) as e:
        raise fail(str(e)) from None
    parameters = json.loads((output / SCENE_FILE).read_text())["parameters"]
    console.print(", ".join(f"{name} = {value:.4g}" for name, value in parameters.items()))
    console.print(f"wrote {output} (scene parameters in {output / SCENE_FILE})")
