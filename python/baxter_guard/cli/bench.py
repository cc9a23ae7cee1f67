"""`baxter-guard bench`: per-stage speed of the core against its baselines, in one run."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.progress import Progress
from rich.table import Table

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.overwrite import OverwriteOption
from baxter_guard.config import ConfigError, load_config
from baxter_guard.io.outputs import OutputRefused, check_output, write_output_file


def is_bench_file(path: Path) -> bool:
    """Whether `path` holds results `bench --json` wrote."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):  # ValueError: not JSON, not UTF-8
        return False
    return isinstance(data, dict) and {"methods", "speedup_core_vs"} <= set(data)


@app.command()
def bench(
    frames: int = typer.Option(300, "--frames", "-n", min=1, help="Frames for the C++ core."),
    baseline_frames: int = typer.Option(
        10, "--baseline-frames", min=1, help="Frames for each (slow) baseline: numpy reference, PCL primitives."
    ),
    json_path: Path = typer.Option(None, "--json", help="Write the results as JSON here."),
    config: Path = typer.Option(None, "--config", "-c", help="TOML or YAML configuration file."),
    overwrite: OverwriteOption = False,
) -> None:
    """Time every pipeline stage of the C++ core and of its baselines (the numpy reference, and PCL
    primitives: pcl::KdTreeFLANN + pcl::Kmeans) on the same frames.

    Example: baxter-guard bench --frames 300 --json bench.json
    """
    from baxter_guard.evaluation.bench import run_bench
    from baxter_guard.robot import load_robot

    output_rule = {"overwrite": overwrite, "inputs": (config,), "is_own": is_bench_file}
    try:
        if json_path:
            check_output(json_path, "bench", **output_rule)
        effective = load_config(config)
    except (OutputRefused, ConfigError) as e:
        raise fail(str(e)) from None
    robot = load_robot(effective.robot, effective.skeleton.spacing_m)
    with Progress(console=console, transient=True) as bar:
        tasks = {
            "core": bar.add_task(f"C++ core ({effective.method.name})", total=frames),
            "core_paper": bar.add_task("C++ core (paper's eq. 9-12)", total=frames),
            "reference_numpy": bar.add_task("numpy reference", total=baseline_frames),
            "pcl_primitives": bar.add_task("PCL primitives", total=baseline_frames),
        }
        results = run_bench(robot, effective, frames, baseline_frames, progress=lambda name: bar.advance(tasks[name]))
    table = Table(
        title=f"per-frame time, ms ({results['valid_points']} valid points, {results['roi_points']} in the ROI)"
    )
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
        try:
            write_output_file(json_path, json.dumps(results, indent=2) + "\n", "bench", **output_rule)
        except OutputRefused as e:
            raise fail(str(e)) from None
        except OSError as e:
            raise fail(f"cannot write {json_path}: {e.strerror or e}") from None
        console.print(f"wrote {json_path}")
