"""Closed-loop scenarios as in the paper's §5.3 (Fig. 16-19): a hand on a scripted path in
absolute time (it does not react to the robot), the method perceiving it, and what should happen."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_guard.sim.paths import ApproachPath
from baxter_guard.sim.scenes import passing_path, smoothstep
from baxter_guard.sim.world import LEFT, World


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    method: str  # replay.METHODS
    duration_s: float
    expect: str  # "avoid", "no_avoidance" or "restore"
    approach_gap_m: float  # where the hand stops, from the arm's surface at the ready pose (negative: inside it)
    approach_start_s: float = 1.5  # the sphere model converges before (eq. 10, ~40 frames)
    approach_duration_s: float = 0.8
    leave_at_s: float | None = None  # the hand goes away again
    passing: bool = False  # a vertical pass beside the arm instead of an approach


SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    Scenario("fast_approach", "a hand rushes at the left forearm (~0.6 m/s) to where the arm is", "proposed",
             4.5, "avoid", approach_gap_m=-0.005),
    Scenario("passing_by", "a hand passes the left arm 0.45 m away", "proposed", 4.0, "no_avoidance",
             approach_gap_m=0.45, passing=True),
    Scenario("approach_and_leave", "a hand comes to 10 cm of the left forearm, stays 1 s, and leaves", "proposed",
             6.0, "restore", approach_gap_m=0.10, leave_at_s=3.3),
    Scenario("fast_approach_previous", "the fast approach perceived by the previous method (same ROI)", "previous",
             4.5, "avoid", approach_gap_m=-0.005),
)}

APPROACH_DIRECTION = (0.4, 1.0, 0.5)  # from the front, outside and above the left arm, as in the simulator's scenes


class HandPath:
    """The palm centre over time (base frame), None when the hand is out of the scene."""

    def __init__(self, scenario: Scenario, world: World):
        self.scenario = scenario
        q = world.ready()
        target = 0.5 * (world.link_origin("left_upper_forearm", q) + world.link_origin("left_lower_forearm", q))
        if scenario.passing:
            self.path = passing_path(world, q, target, scenario.approach_gap_m)
        else:
            self.path = ApproachPath(world, LEFT, q, target, APPROACH_DIRECTION, scenario.approach_gap_m)
        self.forearm_direction = self.path.direction_base

    def palm_base(self, t: float) -> np.ndarray | None:
        s = self.scenario
        if s.passing:
            return self.path.palm_base(smoothstep(t, s.approach_start_s, s.duration_s - 0.3))
        if s.leave_at_s is not None and t >= s.leave_at_s + s.approach_duration_s:
            return None
        coming = smoothstep(t, s.approach_start_s, s.approach_start_s + s.approach_duration_s)
        if s.leave_at_s is not None:
            coming -= smoothstep(t, s.leave_at_s, s.leave_at_s + s.approach_duration_s)
        return self.path.palm_base(coming)
