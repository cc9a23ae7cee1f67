"""What the scripted scenes are built on: the robot, its posed meshes, exact distances to its
arms (from a sphere or from a prop's mesh), and the camera; plus the placement of a prop at a
chosen gap from an arm."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from baxter_guard.camera import default_T_camera_base, invert_transform
from baxter_guard.result import LABEL_ROBOT
from baxter_guard.robot import Robot
from baxter_guard.sim.meshes import BaxterMeshes, Body
from baxter_guard.sim.poses import baxter_ready
from baxter_guard.sim.props import PALM_RADIUS_M
from baxter_guard.sim.truth import ArmSurfaces, _bvh, _transform

LEFT, RIGHT = 1, 2


@dataclass
class World:
    robot: Robot
    meshes: BaxterMeshes
    surfaces: ArmSurfaces
    T_camera_base: np.ndarray
    _mesh_models: dict = field(
        default_factory=dict, repr=False
    )  # id(mesh) -> (mesh, BVH); the mesh keeps the id unique
    _last_posed: tuple[bytes, list[Body]] | None = field(default=None, repr=False)

    @classmethod
    def create(cls, robot: Robot, meshes: BaxterMeshes | None = None, T_camera_base: np.ndarray | None = None) -> World:
        return cls(
            robot,
            meshes or BaxterMeshes(robot),
            ArmSurfaces(),
            default_T_camera_base() if T_camera_base is None else np.asarray(T_camera_base, float),
        )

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

    def posed(self, q: np.ndarray) -> list[Body]:
        """The robot's bodies at joints `q` (the last pose is kept: placing props asks it often)."""
        key = np.asarray(q, dtype=float).tobytes()
        if self._last_posed is None or self._last_posed[0] != key:
            self._last_posed = (key, self.meshes.bodies(q))
        return self._last_posed[1]

    def sphere_gap(
        self, centre_base: np.ndarray, radius_m: float, arm: int, q: np.ndarray, worn: list[Body] = ()
    ) -> float:
        """Gap between a sphere and arm `arm`'s true surface (negative inside)."""
        bodies = self.posed(q) + list(worn)
        return self.surfaces.sphere_gap(bodies, arm, centre_base, radius_m)

    def palm_gap(self, centre_base: np.ndarray, arm: int, q: np.ndarray, worn: list[Body] = ()) -> float:
        """Gap between a palm centred at `centre_base` and arm `arm`'s true surface."""
        return self.sphere_gap(centre_base, PALM_RADIUS_M, arm, q, worn)

    def _model(self, body: Body) -> tuple[object, np.ndarray, float]:
        """The BVH of a body's own-frame mesh and its bounding sphere (centre, radius), built once."""
        entry = self._mesh_models.get(id(body.mesh))
        if entry is None:
            vertices = body.mesh.vertices
            centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
            entry = self._mesh_models[id(body.mesh)] = (
                body.mesh,
                _bvh(vertices, body.mesh.faces),
                centre,
                float(np.linalg.norm(vertices - centre, axis=1).max()),
            )
        return entry[1:]

    def mesh_gap(self, a: Body, b: Body) -> float:
        """Exact distance between the meshes of two bodies (0 where they touch or overlap)."""
        import coal

        (model_a, _, _), (model_b, _, _) = self._model(a), self._model(b)
        return float(
            coal.distance(
                model_a,
                _transform(a.T_base_body),
                model_b,
                _transform(b.T_base_body),
                coal.DistanceRequest(),
                coal.DistanceResult(),
            )
        )

    def prop_gap(self, props: list[Body], arm: int, q: np.ndarray, transient: bool = False) -> float:
        """Exact distance between the meshes of `props` and arm `arm`'s true surface at joints `q`.
        Pairs whose bounding spheres are farther apart than the least gap so far are skipped.
        `transient`: the props' BVHs are not kept (props built for this one query)."""
        arm_bodies = [b for b in self.posed(q) if b.kind == LABEL_ROBOT and b.arm == arm]
        pairs = []
        for prop in props:
            for body in arm_bodies:
                (_, centre_p, radius_p), (_, centre_b, radius_b) = self._model(prop), self._model(body)
                between = np.linalg.norm(
                    prop.T_base_body[:3, :3] @ centre_p
                    + prop.T_base_body[:3, 3]
                    - body.T_base_body[:3, :3] @ centre_b
                    - body.T_base_body[:3, 3]
                )
                pairs.append((between - radius_p - radius_b, prop, body))
        best = np.inf
        for lower_bound, prop, body in sorted(pairs, key=lambda pair: pair[0]):
            if lower_bound >= best:
                break
            best = min(best, self.mesh_gap(prop, body))
        if transient:
            for prop in props:
                self._mesh_models.pop(id(prop.mesh), None)
        return best

    def palm_at_gap(
        self,
        target_base: np.ndarray,
        direction_base: np.ndarray,
        gap_m: float,
        arm: int,
        q: np.ndarray,
        worn: list[Body] = (),
    ) -> np.ndarray:
        """The palm centre on the ray target + s·direction (s > 0) whose gap to the arm is gap_m."""
        return point_at_gap(lambda p: self.palm_gap(p, arm, q, worn), target_base, direction_base, gap_m)


def point_at_gap(
    gap_at: Callable[[np.ndarray], float],
    target_base: np.ndarray,
    direction_base: np.ndarray,
    gap_m: float,
    reach_m: float = 1.5,
) -> np.ndarray:
    """The point on the ray target + s·direction (0 < s <= reach_m) where `gap_at(point)` (the gap
    of a prop placed there) reaches gap_m (bisection; the gap grows along the ray once the prop
    has left the arm)."""
    target = np.asarray(target_base, float)
    direction = np.asarray(direction_base, float) / np.linalg.norm(direction_base)
    lo, hi = 0.0, reach_m
    if gap_at(target + hi * direction) < gap_m:
        raise ValueError(f"no position within {hi} m of {np.round(target, 3).tolist()} is {gap_m} m from the arm")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if gap_at(target + mid * direction) < gap_m:
            lo = mid
        else:
            hi = mid
    return target + hi * direction
