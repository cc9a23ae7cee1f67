"""What moves in a closed-loop scenario. Each obstacle motion is scripted in absolute time (it does
not react to the robot), is placed on the world at the ready pose when the loop is built, and then
gives the bodies it has in the scene at time t (base frame): a hand rushing at a forearm, a hand
passing beside the left arm, a ball thrown past a forearm."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from baxter_guard.result import ARMS
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.paths import ApproachPath, BallisticPath
from baxter_guard.sim.props import HumanHand, ball, pose, unit
from baxter_guard.sim.scene import smoothstep
from baxter_guard.sim.scenes import passing_path
from baxter_guard.sim.world import World


def arm_id(arm: str) -> int:
    """1 for "left", 2 for "right" (the World's and the truth's arm numbers)."""
    if arm not in ARMS:
        raise ValueError(f"unknown arm {arm!r}; choose one of {list(ARMS)}")
    return 1 + ARMS.index(arm)


def forearm_middle_base(world: World, arm: str, q: np.ndarray) -> np.ndarray:
    """Half-way between the arm's forearm joints (w0 and w1) at joints q."""
    return 0.5 * (world.link_origin(f"{arm}_upper_forearm", q) + world.link_origin(f"{arm}_lower_forearm", q))


def mirrored_for(arm: str, direction_left) -> np.ndarray:
    """A direction given for the left arm, mirrored through the robot's x-z plane for the right arm."""
    d = np.array(direction_left, dtype=float)
    if arm_id(arm) == 2:
        d[1] = -d[1]
    return d


class ObstaclePath(Protocol):
    """An obstacle motion placed on the world."""

    arm: str  # the arm it goes for
    gone_s: float | None  # from this time on it is out of the scene; None: it stays to the end

    def bodies(self, t: float) -> list[Body]:
        """Its bodies in the scene at time t; empty when it is out of the scene."""


class ObstacleMotion(Protocol):
    """A scenario's description of one moving obstacle, independent of the world."""

    arm: str

    def path(self, world: World) -> ObstaclePath:
        """The motion placed on `world` at its ready pose."""


APPROACH_DIRECTION_LEFT = (
    0.4,
    1.0,
    0.5,
)  # from the front, outside and above the left arm, as in the simulator's scenes


@dataclass(frozen=True)
class HandApproach:
    """A hand coming from the front, outside and above at the middle of `arm`'s forearm and
    stopping `gap_m` from its surface at the ready pose (negative: that far into where the arm
    is), over `duration_s` from `start_s` (smoothstep); it leaves the way it came from `leave_at_s`
    and is out of the scene once it has left."""

    gap_m: float
    arm: str = "left"
    start_s: float = 1.5  # the sphere model converges before (eq. 10, ~40 frames)
    duration_s: float = 0.8
    leave_at_s: float | None = None

    def path(self, world: World) -> HandApproachPath:
        return HandApproachPath(self, world)


class HandApproachPath:
    def __init__(self, motion: HandApproach, world: World):
        self.motion, self.arm = motion, motion.arm
        q = world.ready()
        self.path = ApproachPath(
            world,
            arm_id(motion.arm),
            q,
            forearm_middle_base(world, motion.arm, q),
            mirrored_for(motion.arm, APPROACH_DIRECTION_LEFT),
            motion.gap_m,
        )
        self.hand = HumanHand(f"{motion.arm}_hand")
        self.gone_s = None if motion.leave_at_s is None else motion.leave_at_s + motion.duration_s

    def palm_base(self, t: float) -> np.ndarray | None:
        m = self.motion
        if self.gone_s is not None and t >= self.gone_s:
            return None
        coming = smoothstep(t, m.start_s, m.start_s + m.duration_s)
        if m.leave_at_s is not None:
            coming -= smoothstep(t, m.leave_at_s, m.leave_at_s + m.duration_s)
        return self.path.palm_base(coming)

    def bodies(self, t: float) -> list[Body]:
        palm = self.palm_base(t)
        return [] if palm is None else self.hand.bodies(palm, self.path.direction_base)


@dataclass(frozen=True)
class HandPass:
    """A hand passing sideways in front of and a little above the left arm (the simulator's
    passing scene), its nearest gap to the arm at the ready pose `gap_m`, from `start_s` to
    `end_s` (smoothstep); it stays where the pass ends."""

    gap_m: float
    start_s: float = 1.5
    end_s: float = 3.7
    arm: str = "left"

    def __post_init__(self) -> None:
        if self.arm != "left":
            raise ValueError(f"the hand passes the left arm only, got arm {self.arm!r}")

    def path(self, world: World) -> HandPassPath:
        return HandPassPath(self, world)


class HandPassPath:
    gone_s = None

    def __init__(self, motion: HandPass, world: World):
        self.motion, self.arm = motion, motion.arm
        q = world.ready()
        self.path = passing_path(world, q, forearm_middle_base(world, motion.arm, q), motion.gap_m)
        self.hand = HumanHand(f"{motion.arm}_hand")

    def bodies(self, t: float) -> list[Body]:
        palm = self.path.palm_base(smoothstep(t, self.motion.start_s, self.motion.end_s))
        return self.hand.bodies(palm, self.path.direction_base)


THROW_DIRECTION_LEFT = (-1.0, -0.1, -0.3)  # from the front (the camera's side) backwards past the arm, falling


@dataclass(frozen=True)
class ThrownBall:
    """A ball of `diameter_m` in free flight under gravity past the middle of `arm`'s forearm,
    outside it: at `nearest_s` it is nearest to the arm's surface at the ready pose, `gap_m` away
    (sphere surface to mesh), moving at `speed_mps` along `THROW_DIRECTION_LEFT` (mirrored for the
    right arm). It is in the scene from `before_s` before to `after_s` after that instant (thrown,
    then gone out of view). `nearest_s` on a control period (1/30 s) makes the loop see the
    nearest approach."""

    gap_m: float
    arm: str = "left"
    speed_mps: float = 3.5
    nearest_s: float = 2.0
    before_s: float = 0.4
    after_s: float = 0.3
    diameter_m: float = 0.07

    def path(self, world: World) -> ThrownBallPath:
        return ThrownBallPath(self, world)


class ThrownBallPath:
    def __init__(self, motion: ThrownBall, world: World):
        self.motion, self.arm = motion, motion.arm
        q = world.ready()
        velocity = unit(mirrored_for(motion.arm, THROW_DIRECTION_LEFT))
        sideways = mirrored_for(motion.arm, (0.0, 1.0, 0.0))
        outward = sideways - velocity * (sideways @ velocity)  # outside the arm, across the flight
        robot = world.meshes.bodies(q)  # posed once for the many gaps the flight's placement measures

        def gap_at(centre_base: np.ndarray) -> float:
            return world.surfaces.sphere_gap(robot, arm_id(motion.arm), centre_base, 0.5 * motion.diameter_m)

        self.flight = BallisticPath(
            gap_at, forearm_middle_base(world, motion.arm, q), outward, velocity, motion.speed_mps, motion.gap_m
        )
        self.pass_s = motion.nearest_s - self.flight.t_nearest_s  # the flight's pass point is reached then
        self.ball = ball(motion.diameter_m)
        self.gone_s = motion.nearest_s + motion.after_s

    def centre_base(self, t: float) -> np.ndarray | None:
        """The ball's centre at time t, None while it is not in the scene."""
        m = self.motion
        if not m.nearest_s - m.before_s <= t <= m.nearest_s + m.after_s:
            return None
        return self.flight.centre_base(t - self.pass_s)

    def bodies(self, t: float) -> list[Body]:
        centre = self.centre_base(t)
        return [] if centre is None else [self.ball.body(pose(t=centre))]
