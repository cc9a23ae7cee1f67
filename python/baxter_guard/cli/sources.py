"""`baxter-guard sources`: the frame sources available on this machine and why the others are not."""

from __future__ import annotations

import json
from typing import Annotated

import typer
from rich.table import Table

from baxter_guard.cli.app import app, console


@app.command("sources")
def sources_command(
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON list instead of a table.")] = False,
) -> None:
    """List the depth-frame sources of `run` and `record` (openni2, freenect, ros): whether each can
    stream on this machine now, the devices found, or what is missing. Exit code 0 either way.

    Example:

        baxter-guard sources
    """
    from baxter_guard.daemon.availability import source_statuses

    statuses = source_statuses()
    if as_json:
        console.print_json(json.dumps([s.to_json() for s in statuses]))
        return
    table = Table(title="frame sources")
    table.add_column("--source")
    table.add_column("available")
    table.add_column("found / missing", overflow="fold")
    table.add_column("sensors", overflow="fold")
    for s in statuses:
        table.add_row(s.name, "[green]yes[/]" if s.available else "[red]no[/]", s.detail, s.sensors)
    console.print(table)
