"""`baxter-guard run` whose ROS frame source can be made to hang, for the watchdog's timer path:
a driver stuck inside its read (the daemon's step blocked) must still trip the watchdog.

Reads `hang` / `resume` lines on stdin; `hang` blocks the source's next read until `resume` (or
stdin's end). The rest of the command line goes to `baxter-guard run`."""

from __future__ import annotations

import sys
import threading

from baxter_guard.cli import main
from baxter_guard.daemon import sources

GATE = threading.Event()
GATE.set()


class HangingRosFrames(sources.RosFrames):
    """RosFrames whose next() waits at GATE first: a read that does not return while hung."""

    def next(self, timeout_s: float):
        GATE.wait()
        return super().next(timeout_s)


def obey_stdin() -> None:
    for line in sys.stdin:
        {"hang": GATE.clear, "resume": GATE.set}[line.strip()]()
    GATE.set()


if __name__ == "__main__":
    sources.RosFrames = HangingRosFrames  # connect_live looks the class up when it is called
    threading.Thread(target=obey_stdin, daemon=True).start()
    sys.argv[0] = "baxter-guard"
    main()
