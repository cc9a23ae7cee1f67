"""Closed-loop scenarios as in the paper's §5.3 (Fig. 16-19): moving obstacles on scripted paths
in absolute time (they do not react to the robot), the method perceiving them, and what should
happen."""

from __future__ import annotations

from dataclasses import dataclass

from baxter_guard.result import ARMS

from .obstacles import HandApproach, HandPass, ObstacleMotion, ThrownBall

# The method (evaluation.methods.METHODS) the scenarios perceive with unless they compare methods.
DEFAULT_METHOD = "guard"

# What a scenario can expect; its expectation holds when all of its conditions do.
EXPECTATIONS = {
    "avoid": "every arm keeps the true distance >= d_c",
    "react": "every arm that an obstacle came within d_o of avoided (eq. 16 velocity non-zero)",
    "no_avoidance": "no joint moves (deviation from the start < RESTORED_RAD)",
    "restore": "the pose is restored after every obstacle has gone",
}


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    method: str  # evaluation.methods.METHODS
    duration_s: float
    expect: tuple[str, ...]  # EXPECTATIONS
    obstacles: tuple[ObstacleMotion, ...]

    def __post_init__(self) -> None:
        unknown = [e for e in self.expect if e not in EXPECTATIONS]
        if unknown or not self.expect:
            raise ValueError(f"scenario {self.name!r}: expect {self.expect!r}; choose from {list(EXPECTATIONS)}")
        if not self.obstacles:
            raise ValueError(f"scenario {self.name!r} has no obstacles")

    @property
    def arms(self) -> list[str]:
        """The arms its obstacles go for, in ARMS order."""
        targeted = {o.arm for o in self.obstacles}
        return [arm for arm in ARMS if arm in targeted]


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario(
            "fast_approach",
            "a hand rushes at the left forearm (~0.6 m/s) to where the arm is",
            DEFAULT_METHOD,
            4.5,
            ("avoid",),
            (HandApproach(gap_m=-0.005),),
        ),
        Scenario(
            "passing_by",
            "a hand passes the left arm 0.45 m away",
            DEFAULT_METHOD,
            4.0,
            ("no_avoidance",),
            (HandPass(gap_m=0.45, end_s=3.7),),
        ),
        Scenario(
            "approach_and_leave",
            "a hand comes to 10 cm of the left forearm, stays 1 s, and leaves",
            DEFAULT_METHOD,
            8.0,
            ("restore",),
            (HandApproach(gap_m=0.10, leave_at_s=3.3),),
        ),
        Scenario(
            "fast_approach_previous",
            "the fast approach perceived by the previous method (same ROI)",
            "previous",
            4.5,
            ("avoid",),
            (HandApproach(gap_m=-0.005),),
        ),
        Scenario(
            "two_hands",
            "a hand rushes at each forearm at once (~0.6 m/s) to where the arm is",
            DEFAULT_METHOD,
            3.5,
            ("react", "avoid"),
            (HandApproach(gap_m=-0.005, arm="left"), HandApproach(gap_m=-0.005, arm="right")),
        ),
        Scenario(
            "thrown_object",
            "a 7 cm ball thrown past the left forearm at 3.5 m/s, 10 cm outside it (within d_o)",
            DEFAULT_METHOD,
            4.5,
            ("react", "avoid", "restore"),
            (ThrownBall(gap_m=0.10, nearest_s=1.8),),
        ),
    )
}
