"""Replay a recording through the guard (docs/formats.md): results.jsonl, optionally the label images,
and the effective configuration, written together into one output directory or not at all."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from ..camera import invert_transform
from ..config import GuardConfig, dump_config
from ..guard import Guard
from ..io.atomic import write_text_atomic
from ..io.outputs import OutputDirectory
from ..io.recording import META_FILE, FrameRecord, Recording, RecordingError, frame_file, write_png
from ..io.results import CONFIG_FILE, RESULTS_FILE, result_line
from ..result import FrameResult
from ..robot import load_robot
from .methods import method_config

LABELS_DIR = "labels"


def recording_guard(recording: Recording, config: GuardConfig) -> Guard:
    """A guard for `config`'s robot seeing through the recording's camera: its T_camera_base
    (eq. 3) and intrinsics (eq. 1), with the depth range limits of `config.camera`. The guard's
    `config` is the effective one, camera included."""
    meta = recording.meta
    if meta.robot != config.robot.name:
        raise RecordingError(
            f"{recording.directory / META_FILE}: recorded robot is '{meta.robot}' but the "
            f"configuration's robot is '{config.robot.name}' (set [robot] name in the configuration)"
        )
    robot = load_robot(config.robot, config.skeleton.spacing_m)
    try:
        meta.joints_for(robot.joint_names, np.zeros(len(meta.joint_names)))
    except ValueError as e:
        raise RecordingError(f"{recording.directory / META_FILE}: {e} (robot '{config.robot.name}')") from None
    effective = config.model_copy(update={"camera": meta.camera_config(config.camera)})
    return Guard(effective, robot, T_camera_base=meta.T_camera_base)


def iter_results(recording: Recording, guard: Guard) -> Iterator[tuple[FrameRecord, FrameResult]]:
    """Every frame of the recording through `guard` (reset first), in order, in memory."""
    guard.reset()
    for record in recording:
        joints = recording.meta.joints_for(guard.joint_names, record.joints)
        yield record, guard.step(record.depth, joints, record.t)


def replay(
    recording_dir: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    config: GuardConfig,
    method: str = "guard",
    labels: bool = False,
    progress: Callable[[int, int], None] | None = None,
    overwrite: bool = False,
) -> dict:
    """Run `method` over every frame of the recording and write OUT/results.jsonl, OUT/config.toml
    and, with `labels`, OUT/labels/NNNNNN.png. OUT appears only once every frame succeeded (an
    earlier replay's OUT is replaced then; anything else at OUT only with `overwrite`, as
    `outputs` rules); on an error OUT is left as it was. `progress(done, total)` is called after
    each frame. Returns {frames, median_ms, fps, wall_s, method, output}:
    median_ms is the core's own per-frame clock, fps what that median sustains."""
    recording = Recording.open(recording_dir)
    guard = recording_guard(recording, method_config(config, method))
    T_base_camera = invert_transform(guard.T_camera_base)
    lines: list[str] = []
    totals_ms: list[float] = []
    start = time.perf_counter()
    with OutputDirectory(out_dir, "replay", overwrite=overwrite, inputs=(recording_dir,)) as stage:
        if labels:
            (stage.path / LABELS_DIR).mkdir()
        for record, result in iter_results(recording, guard):
            line = result_line(record, result, T_base_camera)
            lines.append(json.dumps(line, allow_nan=False))
            totals_ms.append(line["timings_ms"]["total"])
            if labels:
                write_png(stage.path / frame_file(LABELS_DIR, record.index), result.labels)
            if progress is not None:
                progress(len(lines), len(recording))
        write_text_atomic(stage.path / RESULTS_FILE, "\n".join(lines) + "\n")
        write_text_atomic(stage.path / CONFIG_FILE, dump_config(guard.config))
    median_ms = float(np.median(totals_ms))
    return {
        "frames": len(lines),
        "median_ms": median_ms,
        "fps": 1000.0 / median_ms if median_ms > 0 else float("inf"),
        "wall_s": time.perf_counter() - start,
        "method": method,
        "output": str(Path(out_dir)),
    }
