"""The `--overwrite` option of every command that writes, and the rule it relaxes (`outputs`)."""

from __future__ import annotations

from typing import Annotated

import typer

OVERWRITE_HELP = (
    "Write OUT even when what is there is not this command's own earlier output, is read-only or "
    "a symbolic link (the link is replaced, never written through); a device or FIFO is written "
    "into, never replaced. An input is never written over."
)

OverwriteOption = Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)]
