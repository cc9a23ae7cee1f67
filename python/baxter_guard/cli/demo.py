"""`baxter-guard demo`: the closed-loop scenarios on the built-in simulator (no hardware needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.overwrite import OverwriteOption
from baxter_guard.cli.simulate import frame_progress
from baxter_guard.config import ConfigError, load_config
from baxter_guard.io.outputs import OutputDirectory, OutputRefused, check_output
from baxter_guard.robot import RobotFilesError


def _metres(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3f}"


def summary_table(summary: dict) -> Table:
    table = Table(title="closed-loop scenarios")
    for column in (
        "scenario",
        "method",
        "expect",
        "met",
        "min true d (m)",
        "avoided",
        "max EE error (mm)",
        "restore (s)",
        "detection",
        "perception fps",
    ):
        table.add_column(column, justify="left" if column in ("scenario", "method", "expect", "avoided") else "right")
    for name, s in summary["scenarios"].items():
        arms = s["arms"]
        met = (
            "yes"
            if s["expectation_met"]
            else "[red]no: " + ", ".join(e for e, ok in s["expectations"].items() if not ok) + "[/]"
        )
        targeted = s["obstacle_arms"]
        min_true = (
            _metres(arms[targeted[0]]["min_true_distance_m"])
            if len(targeted) == 1
            else " / ".join(f"{arm[0].upper()} {_metres(arms[arm]['min_true_distance_m'])}" for arm in targeted)
        )
        table.add_row(
            name,
            s["method"],
            s["expect"],
            met,
            min_true,
            ", ".join(arm for arm, a in arms.items() if a["avoided"]) or "none",
            f"{1000 * s['max_end_effector_error_m']:.1f}",
            _metres(s["restore_time_s"]),
            f"{100 * s['detection_accuracy']:.0f} %",
            f"{s['perception_fps']:.0f}",
        )
    return table


@app.command()
def demo(
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Folder for summary.json, plots, animations and config.")
    ] = Path("demo-output"),
    scenarios: Annotated[
        Optional[list[str]], typer.Option("--scenario", "-s", help="Scenario to run (repeatable; default: all).")
    ] = None,
    config: Annotated[Optional[Path], typer.Option("--config", "-c", help="TOML or YAML configuration file.")] = None,
    overwrite: OverwriteOption = False,
) -> None:
    """Run the closed-loop avoidance scenarios on the simulator: a hand rushing at the left arm, one
    passing by, one coming and leaving, the rush seen by the previous method, a hand rushing at
    each arm at once, and a ball thrown past the left arm.

    Prints a status line per simulated second and writes OUT/summary.json, OUT/<scenario>.png,
    OUT/<scenario>.gif and OUT/config.toml; OUT appears when every scenario is done, replacing an
    earlier demo's OUT (anything else only with --overwrite).

    Example: baxter-guard demo -o demo-output
    """
    from baxter_guard.closed_loop import SCENARIOS
    from baxter_guard.closed_loop.demo import run_demo

    try:
        check_output(output, "demo", overwrite=overwrite, inputs=(config,))
        effective = load_config(config)
    except (OutputRefused, ConfigError) as e:
        raise fail(str(e)) from None
    with frame_progress() as bar:
        tasks: dict[str, int] = {}

        def on_start(name: str, steps: int) -> None:
            tasks[name] = bar.add_task(name, total=steps)

        def on_step(name: str, step) -> None:
            bar.advance(tasks[name])
            if abs(step.t - round(step.t)) < 1e-6:  # a status line per simulated second
                for arm in SCENARIOS[name].arms:
                    d, truth = step.reported[arm], step.true_distance[arm]
                    bar.console.print(
                        f"  {name} t={step.t:4.1f} s  {arm}: perceived {_metres(d)} m, true {_metres(truth)} m, "
                        f"EE error {1000 * step.ee_error[arm]:.1f} mm, avoiding: {step.avoiding[arm]}"
                    )

        try:
            with OutputDirectory(output, "demo", overwrite=overwrite, inputs=(config,)) as stage:
                summary = run_demo(effective, stage.path, scenarios, on_start, on_step)
        except (RobotFilesError, ValueError, OutputRefused) as e:
            raise fail(str(e)) from None
    console.print(summary_table(summary))
    console.print(f"outputs written to [bold]{output.resolve()}[/]")
