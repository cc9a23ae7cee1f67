"""`baxter-guard demo`, the README's main command: the closed-loop scenarios of the paper's §5.3
on the embedded simulator (real Baxter meshes, Kinect v1 model), written to an output folder:
summary.json, config.toml, and per scenario a plot and an animation.

Scenarios are independent, so they run in parallel worker processes
(`evaluation.parallel.run_parallel`), the longest first so that the workers finish together; each
worker reports its steps for the progress display."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..config import GuardConfig, config_from_dict, dump_config
from ..evaluation.parallel import run_parallel
from ..io.atomic import write_json_atomic, write_text_atomic
from ..robot import load_robot
from ..sim.world import World
from . import SCENARIOS, ClosedLoop
from .run_figures import animation, loop_figure
from .simulation import summarise


def _run_scenario(name: str, config_data: dict, out_dir: Path, updates) -> dict:
    """One scenario in a worker: the closed loop, its plot and animation; returns its summary."""
    config = config_from_dict(config_data)
    world = World.create(load_robot(config.robot, config.skeleton.spacing_m))
    loop = ClosedLoop(world, config, SCENARIOS[name], config.camera, with_wall=False)
    updates.put((name, "start", int(round(SCENARIOS[name].duration_s / loop.dt))))
    run = loop.run(on_step=lambda step: updates.put((name, "step", step)))
    loop_figure(out_dir / f"{name}.png", run, config)
    animation(out_dir / f"{name}.gif", run, config.camera, frame_ms=1000 * loop.dt * loop.keep_every)
    return summarise(run, config)


def run_demo(
    config: GuardConfig,
    out_dir: Path,
    scenarios: list[str] | None = None,
    on_start: Callable[[str, int], None] | None = None,
    on_step: Callable[[str, object], None] | None = None,
    workers: int | None = None,
) -> dict:
    """Run `scenarios` (default: all) and write the outputs; returns summary.json's content.
    `on_start(name, steps)` and `on_step(name, step)` report progress (in this process)."""
    names = scenarios or list(SCENARIOS)
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"unknown scenario(s) {', '.join(unknown)}; known: {', '.join(SCENARIOS)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    config_data = config.model_dump(mode="json")

    def on_update(name: str, kind: str, value) -> None:
        if kind == "start" and on_start:
            on_start(name, value)
        elif kind == "step" and on_step:
            on_step(name, value)

    longest_first = sorted(names, key=lambda name: -SCENARIOS[name].duration_s)
    results = run_parallel(
        {name: (_run_scenario, (name, config_data, out_dir)) for name in longest_first}, on_update, workers
    )
    summary = {
        "scenarios": {name: results[name] for name in names},
        "thresholds": {
            "d_o": config.avoidance.start_distance_m,
            "d_c": config.avoidance.critical_distance_m,
            "d_obs": config.obstacles.obstacle_radius_m,
        },
    }
    write_json_atomic(out_dir / "summary.json", summary)
    write_text_atomic(out_dir / "config.toml", dump_config(config))
    return summary
