"""What the scripted scenes are built on: the robot, its posed meshes, exact distances to its
arms, and the camera; plus the placement of a hand at a chosen gap from an arm."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_guard.camera import default_T_camera_base, invert_transform
from baxter_guard.poses import baxter_ready
from baxter_guard.robot import Robot
from baxter_guard.sim.meshes import BaxterMeshes, Body
from baxter_guard.sim.props import PALM_RADIUS_M
from baxter_guard.sim.truth import ArmSurfaces

LEFT, RIGHT = 1, 2


@dataclass
class World:
    robot: Robot
    meshes: BaxterMeshes
    surfaces: ArmSurfaces
    T_camera_base: np.ndarray

    @classmethod
    def create(cls, robot: Robot, meshes: BaxterMeshes | None = None, T_camera_base: np.ndarray | None = None) -> World:
        return cls(robot, meshes or BaxterMeshes(robot), ArmSurfaces(),
                   default_T_camera_base() if T_camera_base is None else np.asarray(T_camera_base, float))

    @property
    def camera_position_base(self) -> np.ndarray:
        return invert_transform(self.T_camera_base)[:3, 3]

    def ready(self) -> np.ndarray:
        return baxter_ready(self.robot.joint_names)

    def with_joints(self, q: np.ndarray, **offsets: float) -> np.ndarray:
        """q with the named joints moved by the given offsets (radians)."""
        q = np.array(q, dtype=float)
        for name, offset in offsets.items():
            q[self.robot.joint_names.index(name)] += offset
        return q

    def T_base_link(self, link: str, q: np.ndarray) -> np.ndarray:
        return self.robot.pinocchio.frame_pose(link, self.robot.pinocchio.q_from(self.robot.joint_names, q))

    def link_origin(self, link: str, q: np.ndarray) -> np.ndarray:
        return self.T_base_link(link, q)[:3, 3]

    def palm_gap(self, centre_base: np.ndarray, arm: int, q: np.ndarray, worn: list[Body] = ()) -> float:
        """Gap between a palm centred at `centre_base` and arm `arm`'s true surface."""
        bodies = self.meshes.bodies(q) + list(worn)
        return self.surfaces.sphere_gap(bodies, arm, centre_base, PALM_RADIUS_M)

    def palm_at_gap(self, target_base: np.ndarray, direction_base: np.ndarray, gap_m: float, arm: int,
                    q: np.ndarray, worn: list[Body] = ()) -> np.ndarray:
        """The palm centre on the ray target + s·direction (s > 0) whose gap to the arm is gap_m
        (bisection; the gap grows along the ray once the palm has left the arm)."""
        direction = np.asarray(direction_base, float) / np.linalg.norm(direction_base)
        lo, hi = 0.0, 1.5
        if self.palm_gap(target_base + hi * direction, arm, q, worn) < gap_m:
            raise ValueError(f"no palm position within {hi} m of {np.round(target_base, 3).tolist()} is {gap_m} m from the arm")
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if self.palm_gap(target_base + mid * direction, arm, q, worn) < gap_m:
                lo = mid
            else:
                hi = mid
        return target_base + hi * direction
