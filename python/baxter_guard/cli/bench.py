"""`baxter-guard bench`: per-stage speed of the core against its baselines, in one run."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.progress import Progress
from rich.table import Table

from baxter_guard.atomic import write_json_atomic
from baxter_guard.cli.app import app, console, fail
from baxter_guard.config import ConfigError, load_config


@app.command()
def bench(
    frames: int = typer.Option(300, "--frames", "-n", min=1, help="Frames for the C++ core."),
    baseline_frames: int = typer.Option(
        10, "--baseline-frames", min=1, help="Frames for each (slow) baseline: numpy reference, PCL primitives."),
    json_path: Path = typer.Option(None, "--json", help="Write the results as JSON here."),
    config: Path = typer.Option(None, "--config", "-c", help="TOML or YAML configuration file."),
) -> None:
    """Time every pipeline stage of the C++ core and of its baselines (the numpy reference, and PCL
    primitives: pcl::KdTreeFLANN + pcl::Kmeans) on the same frames.

    Example: baxter-guard bench --frames 300 --json bench.json
    """
    from baxter_guard.bench import run_bench
    from baxter_guard.robot import load_robot

    try:
        effective = load_config(config)
    except ConfigError as e:
        raise fail(str(e)) from None
    robot = load_robot(effective.robot, effective.skeleton.spacing_m)
    with Progress(console=console, transient=True) as bar:
        tasks = {"core": bar.add_task(f"C++ core ({effective.method.name})", total=frames),
                 "core_paper": bar.add_task("C++ core (paper's eq. 9-12)", total=frames),
                 "reference_numpy": bar.add_task("numpy reference", total=baseline_frames),
                 "pcl_primitives": bar.add_task("PCL primitives", total=baseline_frames)}
        results = run_bench(robot, effective, frames, baseline_frames, progress=lambda name: bar.advance(tasks[name]))
    table = Table(title=f"per-frame time, ms ({results['valid_points']} valid points, {results['roi_points']} in the ROI)")
    table.add_column("stage")
    for name in results["methods"]:
        table.add_column(name, justify="right")
    for stage in results["methods"]["core"]["stages"]:
        table.add_row(stage, *(f"{m['stages'].get(stage, float('nan')):.2f}" for m in results["methods"].values()))
    for key in ("median_ms", "p99_ms", "fps"):
        table.add_row(key, *(f"{m[key]:.2f}" for m in results["methods"].values()), style="bold")
    console.print(table)
    for name, ratio in results["speedup_core_vs"].items():
        console.print(f"core ({effective.method.name}) takes {1 / ratio:.2f}x the time of {name}")
    if json_path:
        write_json_atomic(json_path, results)
        console.print(f"wrote {json_path}")
