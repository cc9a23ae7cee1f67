"""The closed loop: simulated Kinect → perception core → avoidance law → kinematic robot."""

from baxter_guard.closed_loop.scenarios import SCENARIOS, Scenario
from baxter_guard.closed_loop.simulation import ClosedLoop, LoopRun

__all__ = ["SCENARIOS", "ClosedLoop", "LoopRun", "Scenario"]
