"""Where a hand goes: straight approaches that stop at a chosen gap from an arm's true surface,
and passes beside an arm whose nearest gap is chosen. Both are measured on the meshes when built
(`World.palm_gap`), and map a progress s in [0, 1] to the palm centre in the base frame."""

from __future__ import annotations

import numpy as np

from baxter_guard.sim.props import unit
from baxter_guard.sim.world import World


class ApproachPath:
    """From `start_distance_m` out along `direction_base` to the palm position whose gap to the
    arm is `gap_m` (a negative gap continues that far further in, into where the arm is)."""

    def __init__(self, world: World, arm: int, q: np.ndarray, target_base, direction_base, gap_m: float,
                 start_distance_m: float = 0.35):
        self.direction_base = unit(direction_base)
        end = world.palm_at_gap(np.asarray(target_base, float), self.direction_base, max(gap_m, 0.0), arm, q)
        self.end_base = end + self.direction_base * min(gap_m, 0.0)
        self.start_base = self.end_base + self.direction_base * start_distance_m

    def palm_base(self, s: float) -> np.ndarray:
        return self.start_base + s * (self.end_base - self.start_base)


class PassingPath:
    """A straight pass of length `travel_m` along `along_base`, centred `offset` out from
    `target_base` along `outward_base`, the offset chosen (bisection) so that the nearest gap to the
    arm along the pass is `gap_m`."""

    def __init__(self, world: World, arm: int, q: np.ndarray, target_base, outward_base, along_base, gap_m: float,
                 travel_m: float = 0.7):
        target, outward = np.asarray(target_base, float), unit(outward_base)
        self.along_base, self.travel_m = unit(along_base), travel_m
        samples = np.linspace(-0.5, 0.5, 21) * travel_m

        def nearest_gap(offset: float) -> float:
            return min(world.palm_gap(target + outward * offset + self.along_base * a, arm, q) for a in samples)

        lo, hi = 0.0, 1.5
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if nearest_gap(mid) < gap_m else (lo, mid)
        self.centre_base = target + outward * hi
        self.direction_base = outward  # the human forearm points back along the offset

    def palm_base(self, s: float) -> np.ndarray:
        return self.centre_base + self.along_base * (s - 0.5) * self.travel_m
