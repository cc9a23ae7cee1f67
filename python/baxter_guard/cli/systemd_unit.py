"""`baxter-guard systemd-unit`: a systemd unit running `baxter-guard run` as a service."""

from __future__ import annotations

import getpass
import os
import shutil
import sys
from pathlib import Path
from typing import Annotated

import typer

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.live import SOURCE_HELP, FrameSourceName
from baxter_guard.cli.overwrite import OverwriteOption


def is_unit_file(path: Path) -> bool:
    """Whether `path` holds a unit `systemd-unit` wrote (its Description line)."""
    from baxter_guard.daemon.unit import DESCRIPTION

    try:
        return f"Description={DESCRIPTION}" in path.read_text(encoding="utf-8").splitlines()
    except (OSError, ValueError):  # ValueError: not UTF-8
        return False


@app.command("systemd-unit")
def systemd_unit_command(
    config: Annotated[Path, typer.Option("--config", "-c", help="guard.toml the service runs with.")],
    calibration: Annotated[Path, typer.Option(help="calibration.json the service runs with.")] = Path(
        "calibration.json"
    ),
    source: Annotated[FrameSourceName, typer.Option(help=SOURCE_HELP)] = FrameSourceName.openni2,
    command: Annotated[bool, typer.Option("--command", help="Let the service command Baxter's arms.")] = False,
    output: Annotated[Path, typer.Option("--output", "-o", help="Write the unit here (default: print it).")] = None,
    results: Annotated[Path, typer.Option(help="The service's --output DIR for results.jsonl.")] = None,
    user: Annotated[str, typer.Option(help="User the service runs as (default: you).")] = None,
    overwrite: OverwriteOption = False,
) -> None:
    """Print (or write) a systemd unit that runs `baxter-guard run` with this installation, the given
    files (as absolute paths) and your ROS_MASTER_URI/ROS_IP/ROS_HOSTNAME; it restarts after a
    failure and stops with SIGTERM. Install it with `sudo cp baxter-guard.service /etc/systemd/system/`
    and `sudo systemctl enable --now baxter-guard`. An existing --output is replaced only when it
    is a unit this command wrote (or with --overwrite).

    Example:

        baxter-guard systemd-unit --config guard.toml --calibration calibration.json \\
            --source freenect -o baxter-guard.service
    """
    from baxter_guard.daemon.unit import systemd_unit
    from baxter_guard.io.outputs import OutputRefused, write_output_file

    for what, path in (("configuration", config), ("calibration", calibration)):
        if not path.is_file():
            raise fail(f"{what} file {path} not found: the service needs it at start")
    beside = Path(sys.executable).parent / "baxter-guard"  # the console script of this environment
    executable = beside if beside.is_file() else shutil.which("baxter-guard")
    if executable is None:
        raise fail(f"no baxter-guard executable beside {sys.executable} or on PATH")
    args = [
        "--config",
        str(config.resolve()),
        "--calibration",
        str(calibration.resolve()),
        "--source",
        source.value,
        "--json-logs",
    ]
    if command:
        args.append("--command")
    if results is not None:
        args += ["--output", str(results.resolve())]
    text = systemd_unit(Path(executable), args, user or getpass.getuser(), Path.cwd(), os.environ)
    if output is None:
        console.print(text, end="", highlight=False, markup=False, soft_wrap=True)
        return
    try:
        write_output_file(
            output, text, "systemd-unit", overwrite=overwrite, inputs=(config, calibration), is_own=is_unit_file
        )
    except OutputRefused as e:
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"cannot write {output}: {e.strerror or e}") from None
    console.print(
        f"wrote {output}: install it with `sudo cp {output} /etc/systemd/system/ && "
        f"sudo systemctl enable --now {output.stem}`",
        highlight=False,
        markup=False,
    )
