"""Ground truth of a simulated frame: per-pixel labels, and per arm the true
distance from the visible obstacle points to the true robot surface (the arm's meshes and
anything worn on it), with the two points, in the robot base frame.

Distances are exact mesh distances computed with coal (the collision library that ships with
Pinocchio): each arm body is a BVH built once in its own frame and placed by its pose, and the
visible obstacle points form one point BVH, so each (body, frame) pair costs one query."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from baxter_guard.camera import invert_transform, transform_points
from baxter_guard.result import ARMS, LABEL_NONE, LABEL_OBSTACLE, LABEL_ROBOT
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.raycast import DepthHits


@dataclass
class ArmTruth:
    """The true collision pair of one arm: `distance` from `p_obstacle_base` (a visible obstacle
    point) to `p_robot_base` (on the arm's surface); all None without visible obstacle points."""

    distance: float | None = None
    p_robot_base: np.ndarray | None = None
    p_obstacle_base: np.ndarray | None = None

    def to_json(self) -> dict:
        if self.distance is None:
            return {"distance": None, "p_robot": None, "p_obstacle": None}
        return {
            "distance": self.distance,
            "p_robot": self.p_robot_base.tolist(),
            "p_obstacle": self.p_obstacle_base.tolist(),
        }


def _bvh(vertices: np.ndarray, triangles: np.ndarray):
    import coal

    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), len(vertices))
    model.addVertices(np.ascontiguousarray(vertices, dtype=np.float64))
    model.addTriangles(np.ascontiguousarray(triangles, dtype=np.int32))
    model.endModel()
    return model


def _transform(T: np.ndarray):
    import coal

    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


class ArmSurfaces:
    """Exact distances to the surface of each arm's bodies (robot-kind bodies with `arm` set).

    A body's BVH is built from its own-frame mesh once and placed by its T_base_body each frame;
    BVHs of meshes no longer in view are dropped."""

    def __init__(self) -> None:
        self._models: dict[int, tuple[object, object]] = {}  # id(mesh) -> (mesh, BVH); the mesh keeps the id unique

    def _placed(self, body: Body):
        entry = self._models.get(id(body.mesh))
        if entry is None:
            entry = self._models[id(body.mesh)] = (body.mesh, _bvh(body.mesh.vertices, body.mesh.faces))
        return entry[1], _transform(body.T_base_body)

    def _forget_others(self, bodies: list[Body]) -> None:
        live = {id(b.mesh) for b in bodies}
        for key in [k for k in self._models if k not in live]:
            del self._models[key]

    def distance(self, bodies: list[Body], arm: int, points_base: np.ndarray) -> ArmTruth:
        """The nearest of `points_base` (N, 3) to the robot bodies of arm `arm` (1 left, 2 right)."""
        import coal

        self._forget_others(bodies)
        points_base = np.asarray(points_base, dtype=np.float64).reshape(-1, 3)
        if len(points_base) == 0:
            return ArmTruth()
        index = np.arange(len(points_base))
        cloud = _bvh(points_base, np.column_stack([index, index, index]))  # points as degenerate triangles
        identity = coal.Transform3s()
        best = ArmTruth()
        for body in (b for b in bodies if b.kind == LABEL_ROBOT and b.arm == arm):
            model, placement = self._placed(body)
            result = coal.DistanceResult()
            d = coal.distance(model, placement, cloud, identity, coal.DistanceRequest(), result)
            if best.distance is None or d < best.distance:
                best = ArmTruth(float(d), np.array(result.getNearestPoint1()), points_base[result.b2].copy())
        return best

    def sphere_gap(self, bodies: list[Body], arm: int, centre_base: np.ndarray, radius_m: float) -> float:
        """Distance from a sphere's surface to arm `arm` (negative inside): for placing props."""
        return self.distance(bodies, arm, np.asarray(centre_base, float)[None]).distance - radius_m


def truth_labels(hits: DepthHits, bodies: list[Body], depth: np.ndarray) -> np.ndarray:
    """Per-pixel ground-truth labels (docs/formats.md): the kind of the body the pixel sees, 0 where
    the sensor gave no reading."""
    kinds = np.array([b.kind for b in bodies] + [LABEL_NONE], dtype=np.uint8)
    labels = kinds[np.where(hits.body >= 0, hits.body, len(bodies))]
    labels[depth == 0] = LABEL_NONE
    return labels


def visible_obstacle_points_base(
    hits: DepthHits, bodies: list[Body], depth: np.ndarray, T_camera_base: np.ndarray
) -> np.ndarray:
    """The true surface points of obstacle bodies at pixels where the sensor has a reading."""
    kinds = np.array([b.kind for b in bodies] + [LABEL_NONE])
    mask = (kinds[np.where(hits.body >= 0, hits.body, len(bodies))] == LABEL_OBSTACLE) & (depth > 0)
    return transform_points(invert_transform(T_camera_base), hits.point_camera[mask])


def frame_truth(
    surfaces: ArmSurfaces, hits: DepthHits, bodies: list[Body], depth: np.ndarray, T_camera_base: np.ndarray
) -> tuple[np.ndarray, dict[str, ArmTruth]]:
    """Labels and the per-arm truth of one frame."""
    points = visible_obstacle_points_base(hits, bodies, depth, T_camera_base)
    arms = {name: surfaces.distance(bodies, i + 1, points) for i, name in enumerate(ARMS)}
    return truth_labels(hits, bodies, depth), arms
