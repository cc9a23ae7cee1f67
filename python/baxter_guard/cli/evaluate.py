"""`baxter-guard evaluate`: the paper's Table 1 on simulated scenes with ground truth."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.simulate import frame_progress
from baxter_guard.config import ConfigError, load_config


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f} %"


def results_table(results: dict) -> Table:
    table = Table(title="Table 1 analogue (all scenes pooled)")
    for column in ("method", "detection accuracy", "robot IoU", "unnecessary avoidance", "median |d − d*|", "fps"):
        table.add_column(column, justify="left" if column == "method" else "right")
    for name, m in results["methods"].items():
        error = m["median_distance_error_m"]
        table.add_row(name, _percent(m["detection_accuracy"]), _percent(m["robot_iou"]),
                      f"{m['unnecessary_avoidance']} / {m['scenes_needing_no_avoidance']} scenes",
                      "n/a" if error is None else f"{1000 * error:.1f} mm", f"{m['fps']:.1f}" if m["fps"] else "n/a")
    return table


@app.command("evaluate")
def evaluate_command(
    output: Annotated[Path, typer.Option("--output", "-o", help="Folder for results.json, figures and recordings.")] = Path("evaluation"),
    scenes: Annotated[Optional[list[str]], typer.Option("--scenes", "-s", help="Scenes to run (repeatable; default: all).")] = None,
    frames: Annotated[Optional[int], typer.Option("--frames", "-n", min=2, help="Frames per scene (default: each scene's own).")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the sensor noise.")] = 0,
    recordings: Annotated[Optional[Path], typer.Option(help="Use the recordings in this folder (one sub-folder per scene) instead of simulating.")] = None,
    config: Annotated[Optional[Path], typer.Option("--config", "-c", help="TOML or YAML configuration.")] = None,
) -> None:
    """Run the proposed method, the proposed method with eq. 10's max radius, the previous method
    (same ROI) and the previous method (ROI x2) on the scenes and print the Table 1 analogue; write OUT/results.json and OUT/figures/*.png.

    Simulated recordings are kept in OUT/recordings/<scene> for replay.

    Example:

        baxter-guard evaluate -o evaluation --scenes hand_approach_forearm --scenes hand_passing
    """
    from baxter_guard.evaluate import METHODS, evaluate_recordings
    from baxter_guard.recording import RecordingError
    from baxter_guard.robot import load_robot
    from baxter_guard.sim.scenes import SCENES

    try:
        effective = load_config(config)
    except ConfigError as e:
        raise fail(str(e)) from None
    chosen = scenes or list(SCENES)
    unknown = [s for s in chosen if s not in SCENES]
    if unknown:
        raise fail(f"unknown scene(s) {', '.join(unknown)}; known scenes: {', '.join(SCENES)}")
    robot = load_robot(effective.robot, effective.skeleton.spacing_m)
    try:
        if recordings is None:
            found = _simulate_all(chosen, output / "recordings", effective, frames, seed)
        else:
            found = {s: recordings / s for s in chosen}
            missing = [str(p) for p in found.values() if not (p / "meta.json").is_file()]
            if missing:
                raise fail(f"no recording at {', '.join(missing)}")
        with frame_progress() as bar:
            from baxter_guard.recording import Recording

            tasks = {s: bar.add_task(f"{s} x {len(METHODS)} methods", total=len(Recording.open(p)) * len(METHODS))
                     for s, p in found.items()}
            results = evaluate_recordings(found, effective, robot, output, progress=lambda s: bar.advance(tasks[s]))
    except (RecordingError, ValueError) as e:
        raise fail(str(e)) from None
    console.print(results_table(results))
    console.print(f"wrote {output / 'results.json'} and {output / 'figures'}")


def _simulate_all(scenes: list[str], folder: Path, config, frames: int | None, seed: int) -> dict[str, Path]:
    from baxter_guard.evaluate import simulate_scenes
    from baxter_guard.sim.scenes import SCENES

    with frame_progress() as bar:
        tasks = {s: bar.add_task(f"simulating {s}", total=frames or SCENES[s].default_frames) for s in scenes}
        return simulate_scenes(scenes, folder, config, frames, seed,
                               on_update=lambda s, kind, value: bar.update(tasks[s], completed=value[0], total=value[1]))
