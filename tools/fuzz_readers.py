"""Coverage-guided fuzzing (atheris, libFuzzer) of the readers of a user's files: the configuration
(TOML text through `load_config`) and a recording's meta.json and frames.jsonl (`Recording.open`,
then every frame read). An input must read, or raise the reader's own error (ConfigError,
RecordingError) naming the file; any other exception is a crash, which libFuzzer reports with the
input saved as crash-<sha1> in the working directory.

    python tools/fuzz_readers.py config [CORPUS_DIR] [-max_total_time=10] [-runs=N] [libFuzzer flags]
    python tools/fuzz_readers.py recording ...

Seed inputs (a valid configuration, a valid recording's two files) are written into a temporary
corpus directory when no CORPUS_DIR is given. The recording target splits its input at the first
byte 0x00: meta.json before it, frames.jsonl after."""

from __future__ import annotations

import inspect
import math
import shutil
import sys
import tempfile
import tomllib._parser
from pathlib import Path

import atheris
import numpy as np

import baxter_guard.config
import baxter_guard.io.recording
import baxter_guard.io.textfile
from baxter_guard.config import ConfigError, GuardConfig, dump_config, load_config
from baxter_guard.io.recording import Recording, RecordingError, RecordingMeta, RecordingWriter

TARGETS = ("config", "recording")
T_CAMERA_BASE = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.6], [-1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 0.0, 1.0]])
WORK = Path(tempfile.mkdtemp(prefix="fuzz_readers."))


def instrument(*modules) -> None:
    """Coverage instrumentation of every function and method defined in `modules` (atheris's
    instrument_imports misses the modules of an editable install, which come through its own
    loader; instrument_all takes tens of seconds)."""
    for module in modules:
        for value in list(vars(module).values()):
            members = [value, *vars(value).values()] if isinstance(value, type) else [value]
            for member in members:
                function = getattr(member, "__func__", member)  # staticmethod, classmethod
                if inspect.isfunction(function) and function.__module__ == module.__name__:
                    atheris.instrument_func(function)


def check_config(config: GuardConfig) -> None:
    for section, values in config.model_dump().items():
        for key, value in values.items():
            if isinstance(value, float) and not math.isfinite(value):
                raise AssertionError(f"{section}.{key} = {value!r} validated")


CONFIG_FILE = WORK / "guard.toml"


def fuzz_config(data: bytes) -> None:
    CONFIG_FILE.write_bytes(data)
    try:
        check_config(load_config(CONFIG_FILE))
    except ConfigError as e:
        if str(CONFIG_FILE) not in str(e):
            raise AssertionError(f"the ConfigError does not name {CONFIG_FILE}: {e}") from None


def base_recording(directory: Path) -> Path:
    """A valid recording of two 8x6 frames: the images the fuzzed meta.json and frames.jsonl refer to."""
    meta = RecordingMeta(
        width=8,
        height=6,
        fx=10.0,
        fy=10.0,
        cx=3.5,
        cy=2.5,
        depth_unit_m=0.001,
        T_camera_base=T_CAMERA_BASE,
        joint_names=["a", "b"],
        robot="test",
    )
    with RecordingWriter(directory, meta) as writer:
        writer.add(0.0, np.arange(48, dtype=np.uint16).reshape(6, 8), np.array([0.1, 0.2]))
        writer.add(0.5, np.full((6, 8), 1000, np.uint16), np.array([0.3, 0.4]))
    return directory


RECORDING = base_recording(WORK / "rec")
SEED_META = (RECORDING / "meta.json").read_bytes()
SEED_FRAMES = (RECORDING / "frames.jsonl").read_bytes()


def fuzz_recording(data: bytes) -> None:
    meta, _, frames = data.partition(b"\0")
    (RECORDING / "meta.json").write_bytes(meta)
    (RECORDING / "frames.jsonl").write_bytes(frames)
    try:
        recording = Recording.open(RECORDING)
        for frame in recording:
            if not (math.isfinite(frame.t) and np.all(np.isfinite(frame.joints))):
                raise AssertionError(f"frame {frame.index} read with t {frame.t} and joints {frame.joints}")
    except RecordingError as e:
        if str(RECORDING) not in str(e):
            raise AssertionError(f"the RecordingError does not name a file of {RECORDING}: {e}") from None


def seeds(target: str) -> list[bytes]:
    if target == "config":
        return [dump_config(GuardConfig()).encode(), b"[roi]\nradius_m = 0.3\n", b"[camera]\nfx = 1e400\n"]
    return [SEED_META + b"\0" + SEED_FRAMES, SEED_META + b"\0" + SEED_FRAMES.splitlines(keepends=True)[0]]


def main(argv: list[str]) -> None:
    if len(argv) < 2 or argv[1] not in TARGETS:
        sys.exit(f"usage: {argv[0]} {{{','.join(TARGETS)}}} [CORPUS_DIR] [libFuzzer flags]")
    target, flags = argv[1], argv[2:]
    if not any(not flag.startswith("-") for flag in flags):  # no corpus directory given: the seeds
        corpus = WORK / "corpus"
        corpus.mkdir()
        for i, seed in enumerate(seeds(target)):
            (corpus / f"seed{i}").write_bytes(seed)
        flags.append(str(corpus))
    instrument(baxter_guard.config, baxter_guard.io.recording, baxter_guard.io.textfile, tomllib._parser)
    try:
        atheris.Setup([argv[0], *flags], fuzz_config if target == "config" else fuzz_recording)
        atheris.Fuzz()
    finally:
        shutil.rmtree(WORK, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv)
