"""The committed type stubs of the compiled module (python/baxter_guard/_core.pyi) are what
pybind11-stubgen generates from the module as built: `make stubs` rewrites them after a binding changes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import baxter_guard

STUB = Path(baxter_guard.__file__).with_name("_core.pyi")


def test_core_stubs_match_the_built_module(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pybind11_stubgen",
            "baxter_guard._core",
            "-o",
            str(tmp_path),
            "--numpy-array-use-type-var",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    generated = (tmp_path / "baxter_guard" / "_core.pyi").read_text()
    assert STUB.read_text() == generated, "python/baxter_guard/_core.pyi is stale: run `make stubs`"
