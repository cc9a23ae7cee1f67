"""`baxter-guard calibrate`: estimate T_camera_base from measured point pairs (paper section 2.3)."""

from __future__ import annotations

import json
from enum import Enum
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from baxter_guard.calibration import CalibrationError, calibrate, load_calibration, read_pairs_csv
from baxter_guard.cli.app import app, console, fail
from baxter_guard.cli.overwrite import OverwriteOption
from baxter_guard.io.outputs import OutputRefused, write_output_file

RMS_WARNING_M = 0.010
MAX_TABLE_ROWS = 20  # more pairs: the table shows those with the largest residuals, and counts the rest


class CalibrationMethod(str, Enum):
    rigid = "rigid"
    exact4 = "exact4"


def is_calibration_file(path: Path) -> bool:
    """Whether `path` holds a calibration `calibrate` wrote (one `load_calibration` accepts)."""
    try:
        load_calibration(path)
    except (CalibrationError, OSError, ValueError):  # ValueError: not UTF-8
        return False
    return True


@app.command("calibrate")
def calibrate_command(
    pairs: Annotated[
        Path,
        typer.Argument(
            help="CSV with header x_base,y_base,z_base,x_camera,y_camera,z_camera (metres, any column order).",
            show_default=False,
        ),
    ],
    output: Annotated[Path, typer.Option("--output", "-o", help="Calibration JSON to write.")] = Path(
        "calibration.json"
    ),
    method: Annotated[
        CalibrationMethod,
        typer.Option(help="rigid: least squares over N >= 4 pairs; exact4: the paper's eq. 4 on exactly 4 pairs."),
    ] = CalibrationMethod.rigid,
    overwrite: OverwriteOption = False,
) -> None:
    """Estimate T_camera_base (robot base -> camera, eq. 3) from >= 4 point pairs.

    Each CSV row is one point in both frames (base: end-effector forward kinematics; camera: picked in the cloud).

    Prints the residual of every pair (of the 20 largest, and counts, for more pairs) and the RMS,
    and warns when the RMS exceeds 10 mm. An existing OUTPUT is replaced only when it is a
    calibration file (or with --overwrite); the pairs file never.

    Example:

        baxter-guard calibrate pairs.csv -o calibration.json --method rigid
    """
    try:
        points_base, points_camera = read_pairs_csv(pairs)
    except OSError as e:
        raise fail(f"cannot read {pairs}: {e.strerror or e}") from None
    except CalibrationError as e:  # names the file and line already
        raise fail(str(e)) from None
    try:
        result = calibrate(points_base, points_camera, method=method.value)
    except CalibrationError as e:
        raise fail(f"{pairs}: {e}") from None
    try:
        write_output_file(
            output,
            json.dumps(result.to_json(), indent=2) + "\n",
            "calibrate",
            overwrite=overwrite,
            inputs=(pairs,),
            is_own=is_calibration_file,
        )
    except OutputRefused as e:
        raise fail(str(e)) from None
    except OSError as e:
        raise fail(f"cannot write {output}: {e.strerror or e}") from None

    count, worst = len(result.residuals_m), int(result.residuals_m.argmax())
    shown = range(count) if count <= MAX_TABLE_ROWS else sorted(np.argsort(result.residuals_m)[-MAX_TABLE_ROWS:])
    largest = f"; the {MAX_TABLE_ROWS} largest residuals" if count > MAX_TABLE_ROWS else ""
    table = Table(title=f"Calibration residuals ({result.method}, {count} pairs{largest})")
    table.add_column("pair", justify="right")
    table.add_column("x_base, y_base, z_base (m)", justify="right")
    table.add_column("residual (mm)", justify="right")
    for i in shown:
        style = "bold" if i == worst else None
        table.add_row(
            str(i), ", ".join(f"{v:.3f}" for v in points_base[i]), f"{result.residuals_m[i] * 1e3:.2f}", style=style
        )
    console.print(table)
    if count > MAX_TABLE_ROWS:
        above = int(np.count_nonzero(result.residuals_m > RMS_WARNING_M))
        console.print(
            f"{count} pairs ({count - MAX_TABLE_ROWS} not shown): median residual "
            f"{np.median(result.residuals_m) * 1e3:.2f} mm, {above} above {RMS_WARNING_M * 1e3:.0f} mm"
        )
    console.print(f"RMS: {result.rms_m * 1e3:.2f} mm")
    if result.rms_m > RMS_WARNING_M:
        console.print(
            f"[bold yellow]warning:[/] RMS {result.rms_m * 1e3:.1f} mm exceeds {RMS_WARNING_M * 1e3:.0f} mm; "
            f"check the pairs (pair {worst} has the largest residual)"
        )
    console.print(f"wrote {escape(str(output))}")
