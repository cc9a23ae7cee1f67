"""A systemd unit that runs `baxter-guard run` as a service on the robot PC: started at boot,
restarted after a failure (a sensor not yet plugged in, a ROS master not yet up), stopped with
SIGTERM (which the daemon handles: arms stopped, results closed)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

ROS_VARIABLES = ("ROS_MASTER_URI", "ROS_IP", "ROS_HOSTNAME", "ROS_HOME", "ROS_LOG_DIR")
DESCRIPTION = "baxter_guard: robot self-identification and collision prediction (baxter-guard run)"


def systemd_quote(value: str, expands_variables: bool = True) -> str:
    """`value` as one word of a systemd unit line: `%` specifiers doubled, `$` doubled where the
    line expands variables (ExecStart), and double quotes (with \\ and \" escaped) around a value
    with spaces, quotes or backslashes."""
    value = value.replace("%", "%%")
    if expands_variables:
        value = value.replace("$", "$$")
    if value and not any(c in value for c in " \t\"'\\"):
        return value
    return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'


def systemd_unit(
    executable: Path,
    run_args: Sequence[str],
    user: str,
    working_directory: Path,
    environment: Mapping[str, str],
    restart_s: float = 5.0,
) -> str:
    """The unit text: ExecStart is `executable run ...run_args` (absolute paths expected), with
    the ROS variables of `environment` (those set) passed on."""
    command = " ".join(systemd_quote(a) for a in [str(executable), "run", *run_args])
    lines = [
        "[Unit]",
        f"Description={DESCRIPTION}",
        "Wants=network-online.target",
        "After=network-online.target",
        "",
        "[Service]",
        "Type=simple",
        f"User={user}",
        f"WorkingDirectory={working_directory}",
        *[
            f"Environment={systemd_quote(f'{k}={environment[k]}', expands_variables=False)}"
            for k in ROS_VARIABLES
            if environment.get(k)
        ],
        f"ExecStart={command}",
        "KillSignal=SIGTERM",
        "TimeoutStopSec=15",
        "Restart=on-failure",
        f"RestartSec={restart_s:g}",
        "",
        "[Install]",
        "WantedBy=multi-user.target",
    ]
    return "\n".join(lines) + "\n"
