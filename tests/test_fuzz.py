"""The fuzz targets of tools/fuzz_readers.py, each run for a bounded time: libFuzzer (atheris) mutates
configuration TOML and recording meta.json / frames.jsonl text for FUZZ_SECONDS; no input may
raise anything but the reader's own error naming the file."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("atheris")

FUZZER = Path(__file__).resolve().parent.parent / "tools" / "fuzz_readers.py"
FUZZ_SECONDS = 10
MIN_RUNS = 200  # about 150-300 inputs a second on the 2-core CI machine; fewer means it barely ran


@pytest.mark.parametrize("target", ["config", "recording"])
def test_fuzz_target_finds_no_crash(target, tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            str(FUZZER),
            target,
            f"-max_total_time={FUZZ_SECONDS}",
            "-timeout=10",
            f"-artifact_prefix={tmp_path}/",
            "-print_final_stats=1",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=FUZZ_SECONDS + 120,
    )
    crashes = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(("crash-", "timeout-", "oom-")))
    assert done.returncode == 0 and not crashes, f"{crashes}\n{done.stderr[-4000:]}"
    runs = re.search(r"^Done (\d+) runs in (\d+) second", done.stderr, re.MULTILINE)
    assert runs, done.stderr[-2000:]
    assert int(runs.group(1)) >= MIN_RUNS, runs.group(0)
    coverage = re.search(r"DONE\s+cov: (\d+)", done.stderr)
    assert coverage and int(coverage.group(1)) > 50, "the readers were not instrumented for coverage"
