"""Scene objects that are not in the URDF: a human hand and forearm, a table, a
wall, boxes and a can to operate, a pole, a ball, a carried box, and a sleeve over part of an arm
(the paper's clothing experiment, §5.1).

Every prop is a trimesh primitive built once in its own frame and placed by T_base_body, wrapped
in a `Body` whose kind is its ground-truth label (docs/formats.md); moving a prop only changes its pose,
so the renderer and the ground truth reuse their acceleration structures."""

from __future__ import annotations

import numpy as np
import trimesh

from baxter_guard.result import LABEL_OBJECT, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT
from baxter_guard.sim.meshes import Body

PALM_RADIUS_M = 0.045
HUMAN_FOREARM_RADIUS_M = 0.035
HUMAN_FOREARM_LENGTH_M = 0.28


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"direction {v.tolist()} has no length")
    return v / n


def pose(R: np.ndarray | None = None, t=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T


def rotation_taking_x_to(direction) -> np.ndarray:
    return trimesh.geometry.align_vectors([1.0, 0.0, 0.0], unit(direction))[:3, :3]


def capsule_along_x(start_x: float, end_x: float, radius_m: float) -> trimesh.Trimesh:
    """A capsule on the x axis whose sphere centres are at start_x and end_x."""
    T = pose(rotation_taking_x_to([0, 0, 1]).T, (0.5 * (start_x + end_x), 0.0, 0.0))  # the capsule's z onto x
    return trimesh.creation.capsule(height=end_x - start_x, radius=radius_m, count=[24, 24], transform=T)


class HumanHand:
    """A palm (sphere of PALM_RADIUS_M) and the human forearm behind it. In its own frame the palm
    is at the origin and the forearm runs along +x; `bodies` points +x away from what it reaches for."""

    def __init__(self, name: str = "hand"):
        self.name = name
        self._palm = trimesh.creation.icosphere(subdivisions=3, radius=PALM_RADIUS_M)
        self._forearm = capsule_along_x(PALM_RADIUS_M, PALM_RADIUS_M + HUMAN_FOREARM_LENGTH_M, HUMAN_FOREARM_RADIUS_M)

    def bodies(self, palm_centre_base, forearm_direction_base) -> list[Body]:
        T_base_hand = pose(rotation_taking_x_to(forearm_direction_base), palm_centre_base)
        return [
            Body(f"{self.name}_palm", LABEL_OBSTACLE, self._palm, T_base_body=T_base_hand),
            Body(f"{self.name}_forearm", LABEL_OBSTACLE, self._forearm, T_base_body=T_base_hand),
        ]


def box(name: str, kind: int, extents_m, T_base_box: np.ndarray) -> Body:
    return Body(name, kind, trimesh.creation.box(extents=extents_m), T_base_body=T_base_box)


def table(top_z_m: float = -0.55, x_range_m=(0.45, 1.25), y_range_m=(-0.9, 0.9), thickness_m: float = 0.04) -> Body:
    """A table in front of the robot, below the grippers' reach in the scenes."""
    centre = (0.5 * sum(x_range_m), 0.5 * sum(y_range_m), top_z_m - 0.5 * thickness_m)
    extents = (x_range_m[1] - x_range_m[0], y_range_m[1] - y_range_m[0], thickness_m)
    return box("table", LABEL_OTHER, extents, pose(t=centre))


def wall(x_m: float = -1.0, width_m: float = 6.0, height_m: float = 4.0) -> Body:
    """A wall behind the robot, facing it (+x)."""
    return box("wall", LABEL_OTHER, (0.1, width_m, height_m), pose(t=(x_m - 0.05, 0.0, 0.0)))


class RigidProp:
    """A rigid prop of one mesh, built once in its own frame and placed by `body(T_base_prop)`."""

    def __init__(self, name: str, kind: int, mesh: trimesh.Trimesh):
        self.name, self.kind, self.mesh = name, kind, mesh

    def body(self, T_base_prop: np.ndarray) -> Body:
        return Body(self.name, self.kind, self.mesh, T_base_body=T_base_prop)


def pole(diameter_m: float = 0.02, length_m: float = 1.2) -> RigidProp:
    """A broomstick held by nobody: an obstacle cylinder along its own x axis, centred at its origin."""
    mesh = trimesh.creation.cylinder(
        radius=0.5 * diameter_m, height=length_m, sections=48, transform=pose(rotation_taking_x_to([0, 0, 1]).T)
    )
    return RigidProp("pole", LABEL_OBSTACLE, mesh)


def ball(diameter_m: float = 0.07) -> RigidProp:
    """A thrown ball: an obstacle sphere centred at its origin."""
    return RigidProp("ball", LABEL_OBSTACLE, trimesh.creation.icosphere(subdivisions=4, radius=0.5 * diameter_m))


def obstacle_box(name: str, extents_m) -> RigidProp:
    """A box (carried or held by a person, so an obstacle) centred at its origin, axis-aligned in its frame."""
    return RigidProp(name, LABEL_OBSTACLE, trimesh.creation.box(extents=extents_m))


def held_can(diameter_m: float = 0.066, length_m: float = 0.12, depth_m: float = 0.06) -> RigidProp:
    """The object to operate: a can between the gripper's fingers, its axis along the gripper's x
    and its centre `depth_m` along the gripper's approach axis (z) from the gripper's frame."""
    T_gripper_can = pose(rotation_taking_x_to([0, 0, 1]).T, (0.0, 0.0, depth_m))
    mesh = trimesh.creation.cylinder(radius=0.5 * diameter_m, height=length_m, sections=48, transform=T_gripper_can)
    return RigidProp("held_can", LABEL_OBJECT, mesh)


class HeldBox:
    """The object to operate: a box between the gripper's fingers, `depth_m` along the gripper's
    approach axis (z) from its frame, aligned with it."""

    def __init__(self, extents_m=(0.06, 0.06, 0.10), depth_m: float = 0.05):
        self._mesh = trimesh.creation.box(extents=extents_m, transform=pose(t=(0.0, 0.0, depth_m)))

    def body(self, T_base_gripper: np.ndarray) -> Body:
        return Body("held_box", LABEL_OBJECT, self._mesh, T_base_body=T_base_gripper)


class Sleeve:
    """Clothing over an arm link: the link's convex hull grown by `thickness_m` along its vertex
    normals (cloth drapes over the link's hollows and stands off its surface). Built in the link's
    frame, it moves with the link; its kind is robot (on the robot, though not in the URDF)."""

    def __init__(self, link_mesh: trimesh.Trimesh, thickness_m: float, link: str, arm: int):
        hull = link_mesh.convex_hull
        self._mesh = trimesh.Trimesh(hull.vertices + thickness_m * hull.vertex_normals, hull.faces)
        self.link, self.arm, self.thickness_m = link, arm, thickness_m

    def body(self, T_base_link: np.ndarray) -> Body:
        return Body("sleeve", LABEL_ROBOT, self._mesh, T_base_body=T_base_link, link=self.link, arm=self.arm)
