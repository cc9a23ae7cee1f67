"""`baxter-guard demo`: the embedded demo on the built-in simulator (no hardware needed)."""

from __future__ import annotations

from pathlib import Path

import typer

from baxter_guard.cli.app import app, console, fail
from baxter_guard.config import ConfigError, load_config
from baxter_guard.robot import RobotFilesError


@app.command()
def demo(
    output: Path = typer.Option(Path("demo-output"), "--output", "-o", help="Folder for the summary, figures and config."),
    config: Path = typer.Option(None, "--config", "-c", help="TOML or YAML configuration file."),
) -> None:
    """Run the embedded demo and write its outputs.

    Example: baxter-guard demo -o demo-output
    """
    from baxter_guard.demo import run_skeleton_demo

    try:
        effective = load_config(config)
        with console.status("loading Baxter (KDL + Pinocchio) and computing the skeleton ..."):
            summary = run_skeleton_demo(effective, output)
    except (ConfigError, RobotFilesError, ValueError) as e:
        raise fail(str(e)) from None
    console.print(
        f"Baxter: {summary['joints']} joints, skeleton of {summary['skeleton_segments']} segments and "
        f"{summary['skeleton_points']} points; KDL vs Pinocchio FK max error {summary['kdl_vs_pinocchio_max_abs_error']:.1e}"
    )
    console.print(f"outputs written to [bold]{output.resolve()}[/]")
