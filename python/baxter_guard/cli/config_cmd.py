"""`baxter-guard config`: show the effective configuration."""

from __future__ import annotations

from pathlib import Path

import typer

from baxter_guard.cli.app import app, console, fail
from baxter_guard.config import ConfigError, dump_config, load_config


@app.command("config")
def config_command(
    config: Path = typer.Option(None, "--config", "-c", help="TOML or YAML file to load over the defaults."),
    dump: bool = typer.Option(False, "--dump", help="Print the effective configuration as TOML."),
) -> None:
    """Validate a configuration file and print the effective configuration.

    Example: baxter-guard config --config guard.toml --dump > effective.toml
    """
    try:
        effective = load_config(config)
    except ConfigError as e:
        raise fail(str(e)) from None
    if dump:
        print(dump_config(effective), end="")
    else:
        console.print(f"[green]ok[/]: {config or 'defaults'} is a valid configuration (--dump prints it)")
