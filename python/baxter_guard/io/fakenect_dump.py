"""A recording (docs/formats.md) as a fakenect dump, so that the libfreenect source can be run on it
without a Kinect (Debian's libfreenect-bin: `fakenect DUMP baxter-guard run --source freenect
--freenect-depth raw ...`).

The dump is what fakenect-record writes: INDEX.txt naming one file per frame,
`d-<record time %f>-<device timestamp>.pgm`, each a one-line PGM header "P5 640 480 65535"
followed by the 640×480 11-bit raw values in host byte order (fakenect copies the bytes as they
are, unlike a standard 16-bit PGM). fakenect replays the frames paced by the record times.

Depth becomes raw by the Kinect v1 model of the C++ core (`_core.kinect_raw_from_depth_m`, the
inverse of what FreenectSource applies in raw mode): the nearest raw value, and 2047 (no reading)
for no reading and for depths the sensor cannot report (nearer than 0.300 m, beyond 10 m)."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass

import numpy as np

from .. import _core
from .atomic import write_json_atomic
from .outputs import OutputDirectory
from .recording import Recording, RecordingError

INDEX_FILE = "INDEX.txt"
SUMMARY_FILE = "baxter_guard_dump.json"  # ignored by fakenect, which reads only what INDEX.txt names
SIZE = (640, 480)  # FREENECT_RESOLUTION_MEDIUM, the Kinect v1's depth resolution


@dataclass(frozen=True)
class DumpSummary:
    """What the conversion did: frames written, and over all frames the valid pixels, those that
    became no reading (out of the sensor's range), and the largest and median depth change (m)
    of the raw quantisation on the pixels that stayed valid."""

    frames: int
    valid_pixels: int
    lost_pixels: int
    max_quantisation_m: float
    median_quantisation_m: float


def raw_from_depth(depth: np.ndarray, depth_unit_m: float) -> np.ndarray:
    """Raw 11-bit values of a uint16 depth image in `depth_unit_m` units (0 = no reading)."""
    z_m = np.where(depth > 0, depth.astype(np.float64) * depth_unit_m, 0.0)
    return _core.kinect_raw_from_depth_m(z_m)


def frame_name(t: float, index: int) -> str:
    """fakenect-record's file name: type, record time (seconds), device timestamp (here the frame
    index: a recording does not carry the Kinect's own clock)."""
    return f"d-{t:f}-{index}.pgm"


def write_dump(
    recording: Recording, output: str | os.PathLike[str], on_frame=None, overwrite: bool = False
) -> DumpSummary:
    """Write `recording` as a fakenect dump at `output` (appears complete or not at all; replaces
    an earlier dump, anything else only with `overwrite`, as `outputs` rules); RecordingError
    naming the recording when it is not 640×480. `on_frame(i)` after each frame."""
    meta = recording.meta
    if (meta.width, meta.height) != SIZE:
        raise RecordingError(
            f"{recording.directory}: a Kinect v1 dump is 640x480, the recording is {meta.width}x{meta.height}"
        )
    staged = OutputDirectory(output, "fakenect-dump", overwrite=overwrite, inputs=(recording.directory,))
    try:
        names, valid, lost, changes = [], 0, 0, []
        for i, frame in enumerate(recording):
            raw = raw_from_depth(frame.depth, meta.depth_unit_m)
            name = frame_name(frame.t, frame.index)
            with open(staged.path / name, "wb") as f:
                f.write(b"P5 640 480 65535\n")
                f.write(raw.astype("=u2").tobytes())
            names.append(name)
            had = frame.depth > 0
            kept = had & (raw != _core.KINECT_RAW_NO_READING)
            valid += int(had.sum())
            lost += int(had.sum() - kept.sum())
            back_m = _core.kinect_depth_mm_from_raw(raw[kept]).astype(np.float64) / 1000.0
            changes.append(np.abs(back_m - frame.depth[kept] * meta.depth_unit_m))
            if on_frame is not None:
                on_frame(i)
        (staged.path / INDEX_FILE).write_text("".join(n + "\n" for n in names))
        change = np.concatenate(changes) if changes else np.zeros(0)
        summary = DumpSummary(
            frames=len(names),
            valid_pixels=valid,
            lost_pixels=lost,
            max_quantisation_m=float(change.max()) if change.size else 0.0,
            median_quantisation_m=float(np.median(change)) if change.size else 0.0,
        )
        write_json_atomic(
            staged.path / SUMMARY_FILE,
            {
                "recording": str(recording.directory),
                **asdict(summary),
                "raw_model": "1/z = 3.3309495161 - 0.0030711016 raw (1/m)",
            },
        )
    except BaseException:
        staged.discard()
        raise
    staged.commit()
    return summary
