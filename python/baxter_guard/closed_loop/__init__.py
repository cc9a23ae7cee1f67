"""The closed loop: simulated Kinect → perception core → avoidance law → kinematic robot."""

from baxter_guard.closed_loop.loop import ClosedLoop, LoopRun
from baxter_guard.closed_loop.scenarios import SCENARIOS, Scenario

__all__ = ["SCENARIOS", "ClosedLoop", "LoopRun", "Scenario"]
