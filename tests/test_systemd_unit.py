"""`baxter-guard systemd-unit`: the unit runs this installation's `baxter-guard run` with absolute
paths and the ROS variables, and systemd accepts it."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CLI = [sys.executable, "-c", "from baxter_guard.cli import main; main()", "systemd-unit"]


def unit_lines(text: str) -> dict[str, list[str]]:
    keys: dict[str, list[str]] = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("["):
            key, value = line.split("=", 1)
            keys.setdefault(key, []).append(value)
    return keys


def assert_systemd_accepts(unit: Path) -> None:
    """`systemd-analyze verify` passes the unit; a skip that says so where systemd-analyze is missing
    (the unit's text was checked before)."""
    if shutil.which("systemd-analyze") is None:
        pytest.skip("systemd-analyze is not installed: the unit's text was checked, systemd's acceptance was not")
    verified = subprocess.run(["systemd-analyze", "verify", str(unit)], capture_output=True, text=True, timeout=60)
    assert verified.returncode == 0, verified.stderr


def test_unit_runs_this_installation_with_absolute_paths(tmp_path):
    (tmp_path / "guard.toml").write_text('[robot]\nname = "baxter"\n')
    (tmp_path / "calibration.json").write_text("{}")
    env = {**os.environ, "ROS_MASTER_URI": "http://baxter.local:11311", "ROS_IP": "10.0.0.5"}
    env.pop("ROS_HOSTNAME", None)
    done = subprocess.run(
        [
            *CLI,
            "--config",
            "guard.toml",
            "--calibration",
            "calibration.json",
            "--source",
            "freenect",
            "--command",
            "--results",
            "runs",
            "-o",
            "baxter-guard.service",
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "baxter-guard.service").read_text()
    keys = unit_lines(text)
    assert shlex.split(keys["ExecStart"][0]) == [
        str(Path(sys.executable).parent / "baxter-guard"),
        "run",
        "--config",
        str(tmp_path / "guard.toml"),
        "--calibration",
        str(tmp_path / "calibration.json"),
        "--source",
        "freenect",
        "--json-logs",
        "--command",
        "--output",
        str(tmp_path / "runs"),
    ]
    assert keys["Environment"] == ["ROS_MASTER_URI=http://baxter.local:11311", "ROS_IP=10.0.0.5"]
    assert keys["KillSignal"] == ["SIGTERM"] and keys["Restart"] == ["on-failure"]
    assert keys["WorkingDirectory"] == [str(tmp_path)]
    assert_systemd_accepts(tmp_path / "baxter-guard.service")


def test_missing_configuration_is_named(tmp_path):
    done = subprocess.run([*CLI, "--config", str(tmp_path / "absent.toml")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert f"configuration file {tmp_path / 'absent.toml'} not found" in " ".join(done.stderr.split())


@pytest.mark.parametrize(
    "value, word",
    [
        ("plain", "plain"),
        ("a b", '"a b"'),
        ("x'y", '"x\'y"'),
        ('q"\\', '"q\\"\\\\"'),
        ("50%", "50%%"),
        ("$HOME", "$$HOME"),
        ("", '""'),
    ],
)
def test_words_are_quoted_for_systemd(value, word):
    from baxter_guard.daemon.unit import systemd_quote

    assert systemd_quote(value) == word
    assert systemd_quote("$x", expands_variables=False) == "$x"  # Environment= does not expand


def test_unit_with_spaces_in_paths_verifies(tmp_path):
    from baxter_guard.daemon.unit import systemd_unit

    (tmp_path / "a b").mkdir()
    text = systemd_unit(
        Path("/usr/bin/true"),
        ["--config", str(tmp_path / "a b" / "guard.toml")],
        "root",
        tmp_path,
        {"ROS_HOME": str(tmp_path / "a b")},
    )
    keys = unit_lines(text)
    assert shlex.split(keys["Environment"][0]) == [f"ROS_HOME={tmp_path / 'a b'}"]
    assert shlex.split(keys["ExecStart"][0]) == [
        "/usr/bin/true",
        "run",
        "--config",
        str(tmp_path / "a b" / "guard.toml"),
    ]
    (tmp_path / "t.service").write_text(text)
    assert_systemd_accepts(tmp_path / "t.service")
