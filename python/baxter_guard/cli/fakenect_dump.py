"""`baxter-guard fakenect-dump`: a recording as a dump that Debian's fakenect replays through libfreenect."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.overwrite import OverwriteOption


@app.command("fakenect-dump")
def fakenect_dump_command(
    recording: Annotated[
        Path, typer.Argument(help="Recording directory (640x480).", metavar="DIR", show_default=False)
    ],
    output: Annotated[
        Path,
        typer.Option(
            "--output",
            "-o",
            help="Dump directory to write (replaces an earlier dump; anything else there only with --overwrite).",
            metavar="DUMP",
            show_default=False,
        ),
    ],
    overwrite: OverwriteOption = False,
) -> None:
    """Convert a recording's depth to the Kinect v1's raw 11-bit values and write it as a fakenect
    dump (INDEX.txt and d-TIME-STAMP.pgm, as fakenect-record writes them), paced by the recording's
    timestamps. Depths the sensor cannot report become no reading (2047).

    Example:

        baxter-guard fakenect-dump recordings/hand-approach -o dumps/hand-approach

        fakenect dumps/hand-approach baxter-guard record --source freenect --freenect-depth raw -o recordings/again
    """
    from baxter_guard.io.fakenect_dump import write_dump
    from baxter_guard.io.recording import Recording

    columns = (TextColumn("writing dump"), BarColumn(), MofNCompleteColumn())
    try:
        source = Recording.open(recording)
        with Progress(*columns, console=console, transient=True, disable=not console.is_terminal) as bar:
            task = bar.add_task("dump", total=len(source))
            summary = write_dump(
                source, output, on_frame=lambda i: bar.update(task, completed=i + 1), overwrite=overwrite
            )
    except (ValueError, FileExistsError) as e:  # RecordingError is a ValueError, OutputRefused a FileExistsError
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"{e.filename or output}: {e.strerror or e}") from None
    console.print(
        f"{summary.frames} frames to [bold]{escape(str(output))}[/]: raw quantisation max "
        f"{summary.max_quantisation_m * 1000:.1f} mm, median {summary.median_quantisation_m * 1000:.1f} mm; "
        f"{summary.lost_pixels} of {summary.valid_pixels} readings out of the sensor's range",
        highlight=False,
    )
