"""Where props and arms go: straight approaches that stop at a chosen gap from an arm's true
surface, passes beside an arm whose nearest gap is chosen, ballistic flights whose nearest gap is
chosen, and joint motions that stop at a chosen gap from a static prop. All are measured on the
meshes when built (`World.palm_gap`, `World.prop_gap` or a given gap function), and map a
progress s in [0, 1] (or a flight time) to a position in the base frame (or to joints)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import minimize_scalar

from baxter_guard.sim.props import unit
from baxter_guard.sim.world import World, point_at_gap

GRAVITY_BASE = np.array([0.0, 0.0, -9.81])  # m/s², the base frame's z is up

GapAt = Callable[[np.ndarray], float]  # the gap to the arm(s) of a prop placed at a point (base frame)


def tilted(direction_base, tilt_rad: float, azimuth_rad: float) -> np.ndarray:
    """`direction_base` turned by `tilt_rad` away from itself, towards the side `azimuth_rad` around
    it (0: towards base z projected off the direction, or base x when the direction is vertical)."""
    d = unit(direction_base)
    reference = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.95 else np.array([1.0, 0.0, 0.0])
    side = unit(reference - d * (reference @ d))
    side = np.cos(azimuth_rad) * side + np.sin(azimuth_rad) * np.cross(d, side)
    return np.cos(tilt_rad) * d + np.sin(tilt_rad) * side


def nearest_along(
    gap_at: GapAt, points: Callable[[float], np.ndarray], low: float, high: float, samples: int = 41
) -> tuple[float, float]:
    """The least gap of the points along a curve `points(u)`, u in [low, high], and its u: the
    best of `samples` even samples, refined (bounded Brent) between its neighbours."""
    us = np.linspace(low, high, samples)
    gaps = [gap_at(points(u)) for u in us]
    i = int(np.argmin(gaps))
    lo, hi = us[max(i - 1, 0)], us[min(i + 1, samples - 1)]
    refined = minimize_scalar(
        lambda u: gap_at(points(u)), bounds=(lo, hi), method="bounded", options={"xatol": 1e-5 * (high - low)}
    )
    return (float(refined.fun), float(refined.x)) if refined.fun < gaps[i] else (float(gaps[i]), float(us[i]))


def offset_for_nearest_gap(nearest_gap: Callable[[float], float], gap_m: float, reach_m: float = 1.5) -> float:
    """The offset in [0, reach_m] at which `nearest_gap(offset)` (growing with it) is gap_m (bisection)."""
    lo, hi = 0.0, reach_m
    if nearest_gap(hi) < gap_m:
        raise ValueError(f"no offset within {reach_m} m gives a nearest gap of {gap_m} m")
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if nearest_gap(mid) < gap_m else (lo, mid)
    return hi


class ApproachPath:
    """From `start_distance_m` out along `direction_base` to the position whose gap to the arm is
    `gap_m` (a negative gap continues that far further in, into where the arm is). The gap is the
    palm's (`World.palm_gap`) unless `gap_at` gives the gap of another prop placed at a point."""

    def __init__(
        self,
        world: World,
        arm: int,
        q: np.ndarray,
        target_base,
        direction_base,
        gap_m: float,
        start_distance_m: float = 0.35,
        gap_at: GapAt | None = None,
    ):
        self.direction_base = unit(direction_base)
        gap_at = gap_at or (lambda p: world.palm_gap(p, arm, q))
        end = point_at_gap(gap_at, np.asarray(target_base, float), self.direction_base, max(gap_m, 0.0))
        self.end_base = end + self.direction_base * min(gap_m, 0.0)
        self.start_base = self.end_base + self.direction_base * start_distance_m

    def palm_base(self, s: float) -> np.ndarray:
        return self.start_base + s * (self.end_base - self.start_base)


class PassingPath:
    """A straight pass of length `travel_m` along `along_base`, centred `offset` out from
    `target_base` along `outward_base`, the offset chosen (bisection) so that the nearest gap to the
    arm along the pass is `gap_m`. That gap is the palm's to `arm` (sampled along the pass, the
    least sample refined) unless `swept_gap(start_base, end_base)` gives the least gap of another
    prop along a straight pass between two points."""

    def __init__(
        self,
        world: World,
        arm: int,
        q: np.ndarray,
        target_base,
        outward_base,
        along_base,
        gap_m: float,
        travel_m: float = 0.7,
        swept_gap: Callable[[np.ndarray, np.ndarray], float] | None = None,
    ):
        target, outward = np.asarray(target_base, float), unit(outward_base)
        self.along_base, self.travel_m = unit(along_base), travel_m
        half = 0.5 * travel_m * self.along_base

        def palm_along(start: np.ndarray, end: np.ndarray) -> float:
            return nearest_along(
                lambda p: world.palm_gap(p, arm, q), lambda s: start + s * (end - start), 0.0, 1.0, samples=21
            )[0]

        swept_gap = swept_gap or palm_along
        offset = offset_for_nearest_gap(
            lambda o: swept_gap(target + outward * o - half, target + outward * o + half), gap_m
        )
        self.centre_base = target + outward * offset
        self.direction_base = outward  # the human forearm points back along the offset

    def palm_base(self, s: float) -> np.ndarray:
        return self.centre_base + self.along_base * (s - 0.5) * self.travel_m


class BallisticPath:
    """A free flight under gravity whose velocity at its nearest approach is `speed_mps` along
    `velocity_direction_base`; the nearest approach point lies out from `target_base` along
    `outward_base`, chosen (bisection) so that the least gap along the flight is `gap_m`.
    `centre_base(t)` is the centre t seconds after the pass point (the least gap is within
    `t_nearest_s` of it, a few ms); flight times within ±`window_s` of it are searched."""

    def __init__(
        self,
        gap_at: GapAt,
        target_base,
        outward_base,
        velocity_direction_base,
        speed_mps: float,
        gap_m: float,
        window_s: float = 0.3,
    ):
        target, outward = np.asarray(target_base, float), unit(outward_base)
        self.velocity_base = speed_mps * unit(velocity_direction_base)

        def nearest(pass_base: np.ndarray) -> tuple[float, float]:
            return nearest_along(gap_at, lambda t: self._flight(pass_base, t), -window_s, window_s, samples=61)

        self.pass_base = target + outward * offset_for_nearest_gap(lambda o: nearest(target + outward * o)[0], gap_m)
        self.gap_m, self.t_nearest_s = nearest(self.pass_base)

    def _flight(self, pass_base: np.ndarray, t_s: float) -> np.ndarray:
        return pass_base + self.velocity_base * t_s + 0.5 * GRAVITY_BASE * t_s * t_s

    def centre_base(self, t_s: float) -> np.ndarray:
        return self._flight(self.pass_base, t_s)


class JointStop:
    """Joints moving from `q_start` along `q_step` (q_start + s·q_step, s in [0, 1]) that stop at
    the s where the gap to the static `props` first reaches `gap_m` (bisection; the arm nears the
    props as s grows). `joints(s)` maps a progress s in [0, 1] to the joints, 1 being the stop."""

    def __init__(self, world: World, arm: int, q_start: np.ndarray, q_step: np.ndarray, props: list, gap_m: float):
        self.q_start, self.q_step = np.asarray(q_start, float), np.asarray(q_step, float)

        def gap(s: float) -> float:
            return world.prop_gap(props, arm, self.q_start + s * self.q_step)

        if gap(0.0) <= gap_m or gap(1.0) >= gap_m:
            raise ValueError(
                f"the motion must start farther than {gap_m} m from the props (got {gap(0.0):.3f}) "
                f"and end nearer (got {gap(1.0):.3f})"
            )
        lo, hi = 0.0, 1.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if gap(mid) > gap_m else (lo, mid)
        self.s_stop = lo

    def joints(self, s: float) -> np.ndarray:
        return self.q_start + s * self.s_stop * self.q_step
