"""The per-frame pipeline of docs/pipeline.md in plain numpy: a test oracle for the C++ core and a
benchmark baseline. Written for clarity, not speed; every stage is one small function named after
it, and equation numbers are the paper's (Wang et al., collision prediction of a dual-arm robot
based on a 3D point cloud).

Stage 1 is its own too: forward kinematics read from the URDF with xml.etree (no KDL, no
urdfdom) and the skeleton of the definition file built from it, so that a wrong link pose or
interpolation point in the core shows against this one.

Numerical conventions, which the C++ core follows so that both give the same results:
- everything is float64; a dot product is `u_x v_x + u_y v_y + u_z v_z` in that order, a norm its
  square root;
- nearest / farthest searches compare squared distances and break ties towards the lowest index;
- sums of points (centroids) are accumulated sequentially in raster order, then divided by the count.
The core keeps the cloud, the superpixel means and the point distances in float32 (sums and the
collision stage in float64), so its numbers differ from these by float32 rounding (~1e-7 m), and a
decision can differ only for a point within that rounding of a tie.
"""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from ..config import CameraConfig, GuardConfig
from ..kinematics import Arm, SkeletonFrame
from ..result import (
    ARMS,
    LABEL_NONE,
    LABEL_OBJECT,
    LABEL_OBSTACLE,
    LABEL_OTHER,
    LABEL_ROBOT,
    SUPERPIXEL_EMPTY,
    ArmResult,
    FrameResult,
)
from ..robot import Robot
from ..skeleton import PointSpec, SkeletonSpec

ARM_CODES = {"left": int(Arm.LEFT), "right": int(Arm.RIGHT)}  # SkeletonFrame.segment_arm values
CHAIN_ARM_CODES = {"body": int(Arm.BODY), **ARM_CODES}
_CHUNK = 512  # rows per block in the brute-force nearest searches (bounds memory only)


# --- geometry helpers ---------------------------------------------------------------------------


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot product over the last axis (length 3), summed x, y, z in that order."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def _norm(u: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(u, u))


def _centroids(points: np.ndarray, labels: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(sums / counts, counts) per label 0..k-1; sums are sequential in point order (bincount).
    Rows of labels without points are NaN."""
    counts = np.bincount(labels, minlength=k)
    sums = np.column_stack([np.bincount(labels, weights=points[:, c], minlength=k) for c in range(3)])
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / counts[:, None], counts


def nearest_index(points: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point, the index of the nearest centre (squared Euclidean distance, ties towards
    the lowest index) and that squared distance."""
    index = np.empty(len(points), dtype=np.int64)
    squared = np.empty(len(points))
    for start in range(0, len(points), _CHUNK):
        block = points[start : start + _CHUNK]
        d2 = (
            (block[:, 0, None] - centres[None, :, 0]) ** 2
            + (block[:, 1, None] - centres[None, :, 1]) ** 2
            + (block[:, 2, None] - centres[None, :, 2]) ** 2
        )
        rows = slice(start, start + len(block))
        index[rows] = np.argmin(d2, axis=1)
        squared[rows] = d2[np.arange(len(block)), index[rows]]
    return index, squared


def _segment_parameter(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """t of the nearest point a + t (b - a) of segment a-b (a, b: (3,) or one per point):
    dot(p - a, b - a) / |b - a|^2 clamped to [0, 1]; 0 for a zero-length segment."""
    ab = b - a
    length2 = _dot(ab, ab)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(length2 > 0.0, np.clip(_dot(points - a, ab) / length2, 0.0, 1.0), 0.0)


def nearest_segment_point(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The point a + t (b - a) of segment a-b nearest each point."""
    return a + _segment_parameter(points, a, b)[:, None] * (b - a)


def point_segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact distance |p - (a + t (b - a))| from each point to segment a-b (column by column)."""
    t, ab = _segment_parameter(points, a, b), b - a
    dx, dy, dz = (points[:, c] - (a[..., c] + t * ab[..., c]) for c in range(3))
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def distance_to_segments(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min over segments of the exact point-to-segment distance (eq. 6 made exact), and the index
    of the nearest segment (ties: lowest). Without segments: inf and -1."""
    best = np.full(len(points), np.inf)
    segment = np.full(len(points), -1, dtype=np.int64)
    for s in range(len(starts)):
        d = point_segment_distance(points, starts[s], ends[s])
        nearer = d < best
        best = np.where(nearer, d, best)
        segment[nearer] = s
    return best, segment


def arm_segments(skeleton: SkeletonFrame, arm: str) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of the segments that are movable links of `arm` (eq. 12)."""
    mask = (skeleton.segment_arm == ARM_CODES[arm]) & skeleton.segment_movable
    return skeleton.segment_start_camera[mask], skeleton.segment_end_camera[mask]


def arm_spheres(skeleton: SkeletonFrame, arm: str) -> np.ndarray:
    """Indices k of the interpolation points x_k on `arm`'s movable links (§3.5)."""
    return np.flatnonzero((skeleton.point_arm == ARM_CODES[arm]) & skeleton.point_movable)


def surface_points(targets: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """centre + v (r / |v|), v = target - centre: the centre moved r towards the target (the centre
    itself where they coincide)."""
    v = targets - centres
    n = _norm(v)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(n > 0.0, radii / n, 0.0)
    return centres + v * scale[:, None]


# --- stage 1: skeleton (eq. 2, 3, 5) ------------------------------------------------------------


def _floats(text: str | None, default: tuple[float, float, float]) -> np.ndarray:
    return np.array(default if text is None else [float(v) for v in text.split()], dtype=np.float64)


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by `angle` about the unit vector `axis`."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str  # revolute, continuous, prismatic or fixed
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) T_parent_joint
    axis: np.ndarray  # (3,) unit, in the joint frame


class UrdfKinematics:
    """Forward kinematics (eq. 2) of a URDF's kinematic tree, read with xml.etree: T_base_link =
    product over the joints from the root link of origin · motion(q). Mimic tags are ignored: every
    movable joint takes its own value, as KDL's tree does."""

    MOVABLE = ("revolute", "continuous", "prismatic")

    def __init__(self, urdf_path: str | Path):
        root = ET.parse(str(urdf_path)).getroot()
        self.joints: list[UrdfJoint] = []
        for element in root.findall("joint"):
            kind = element.get("type")
            if kind not in (*self.MOVABLE, "fixed"):
                raise ValueError(f"{urdf_path}: joint {element.get('name')!r} of type {kind!r} is not supported")
            origin = element.find("origin")
            T = np.eye(4)
            if origin is not None:
                T[:3, :3] = _rpy(*_floats(origin.get("rpy"), (0.0, 0.0, 0.0)))
                T[:3, 3] = _floats(origin.get("xyz"), (0.0, 0.0, 0.0))
            axis_element = element.find("axis")
            axis = _floats(None if axis_element is None else axis_element.get("xyz"), (1.0, 0.0, 0.0))
            self.joints.append(
                UrdfJoint(
                    element.get("name"),
                    kind,
                    element.find("parent").get("link"),
                    element.find("child").get("link"),
                    T,
                    axis / np.linalg.norm(axis),
                )
            )
        links = [link.get("name") for link in root.findall("link")]
        children = {j.child for j in self.joints}
        roots = [link for link in links if link not in children]
        if len(roots) != 1:
            raise ValueError(f"{urdf_path}: expected one root link, found {roots}")
        self.base_frame = roots[0]
        self._children: dict[str, list[UrdfJoint]] = {}
        for joint in self.joints:
            self._children.setdefault(joint.parent, []).append(joint)

    @property
    def movable_joint_names(self) -> list[str]:
        return [j.name for j in self.joints if j.kind in self.MOVABLE]

    def link_poses(self, positions: Mapping[str, float]) -> dict[str, np.ndarray]:
        """T_base_link (4, 4) of every link for the movable joints' positions (by name)."""
        poses = {self.base_frame: np.eye(4)}
        stack = [self.base_frame]
        while stack:
            parent = stack.pop()
            for joint in self._children.get(parent, []):
                motion = np.eye(4)
                if joint.kind in ("revolute", "continuous"):
                    motion[:3, :3] = _axis_angle(joint.axis, float(positions[joint.name]))
                elif joint.kind == "prismatic":
                    motion[:3, 3] = float(positions[joint.name]) * joint.axis
                poses[joint.child] = poses[parent] @ joint.origin @ motion
                stack.append(joint.child)
        return poses


class ReferenceSkeleton:
    """The skeleton of a definition file (urdf/<robot>_skeleton.yaml) on UrdfKinematics: chains of
    points, one segment per consecutive pair; segments from a chain's `movable_from` on are its
    arm's movable links; each segment is cut into m = max(1, ceil(length / spacing)) equal parts
    and its points x_k are a + (j / m)(b - a) for j = 0 .. m - 1, and j = m too on the last
    segment of a chain (eq. 5)."""

    def __init__(self, urdf_path: str | Path, spec: SkeletonSpec, spacing_m: float, joint_names: Sequence[str]):
        self.kinematics = UrdfKinematics(urdf_path)
        if sorted(joint_names) != sorted(self.kinematics.movable_joint_names):
            raise ValueError(
                f"joint names {list(joint_names)} are not the URDF's movable joints "
                f"{self.kinematics.movable_joint_names}"
            )
        self.joint_names = list(joint_names)
        self.spacing_m = float(spacing_m)
        self.segments: list[tuple[PointSpec, PointSpec, int, bool, bool]] = []  # start, end, arm, movable, closes
        self.segment_names: list[str] = []
        for chain in spec.chains:
            n = len(chain.points) - 1
            for s in range(n):
                a, b = chain.points[s], chain.points[s + 1]
                movable = chain.movable_from is not None and s >= chain.movable_from
                self.segments.append((a, b, CHAIN_ARM_CODES[chain.arm], movable, s == n - 1))
                self.segment_names.append(f"{chain.name}: {a.frame} -> {b.frame}")
        self.end_effectors = (spec.end_effectors.left, spec.end_effectors.right)

    def compute(self, q: np.ndarray, T_camera_base: np.ndarray) -> SkeletonFrame:
        """The skeleton at joint vector q (joint_names order) in the camera frame (eq. 3)."""
        poses = self.kinematics.link_poses(dict(zip(self.joint_names, np.asarray(q, dtype=np.float64))))
        T_camera_link = {}

        def place(point: PointSpec) -> np.ndarray:
            if point.frame not in T_camera_link:
                T_camera_link[point.frame] = T_camera_base @ poses[point.frame]
            T = T_camera_link[point.frame]
            return T[:3, :3] @ np.asarray(point.offset, dtype=np.float64) + T[:3, 3]

        starts, ends, points, point_segment = [], [], [], []
        for s, (a_spec, b_spec, _arm, _movable, closes) in enumerate(self.segments):
            a, b = place(a_spec), place(b_spec)
            starts.append(a)
            ends.append(b)
            m = max(1, math.ceil(float(np.linalg.norm(b - a)) / self.spacing_m - 1e-9))
            for j in range(m + 1 if closes else m):
                points.append(a + (j / m) * (b - a))
                point_segment.append(s)
        return SkeletonFrame(
            segment_names=list(self.segment_names),
            segment_start_camera=np.array(starts),
            segment_end_camera=np.array(ends),
            segment_arm=np.array([seg[2] for seg in self.segments], dtype=np.int64),
            segment_movable=np.array([seg[3] for seg in self.segments], dtype=bool),
            points_camera=np.array(points),
            point_segment=np.array(point_segment, dtype=np.int64),
            end_effectors_camera=np.array([place(e) for e in self.end_effectors]),
        )


# --- stages 2-3: cloud and region of interest ---------------------------------------------------


def cloud_from_depth(depth: np.ndarray, camera: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 1: the valid points (N, 3) in raster order and their row-major pixel indices v*W + u.
    z = D * depth_unit_m is valid iff D > 0 and min_depth_m <= z <= max_depth_m;
    x = ((u - cx) z) / fx, y = ((v - cy) z) / fy."""
    z = depth.astype(np.float64) * camera.depth_unit_m
    valid = (depth > 0) & (z >= camera.min_depth_m) & (z <= camera.max_depth_m)
    pixels = np.flatnonzero(valid)
    v, u = np.divmod(pixels, depth.shape[1])
    z = z.ravel()[pixels]
    points = np.column_stack([(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z])
    return points, pixels


def roi(points: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6-7: (mask of p with d(p) < r_ROI, d(p) for every point), d the exact distance to the
    nearest skeleton segment."""
    d = distance_to_segments(points, starts, ends)[0]
    return d < radius, d


# --- stage 4: superpixels (eq. 8, Remark 4) -----------------------------------------------------


@dataclass
class KMeansResult:
    labels: np.ndarray  # (N,) int64 cluster of each point, from the last assignment
    means: np.ndarray | None  # (k, 3) after the last update; None if never seeded
    iterations: int  # assignment/update passes run this frame (0 without points)


def seed_means(points: np.ndarray, k: int) -> np.ndarray:
    """Farthest-point sampling: seed 0 is the point nearest the centroid, seed j the point with the
    largest squared distance to its nearest chosen seed; with fewer than k points the remaining
    means are copies of seed 0."""
    centroid = _centroids(points, np.zeros(len(points), dtype=np.int64), 1)[0]
    chosen = [int(nearest_index(centroid, points)[0][0])]
    nearest_seed_d2 = nearest_index(points, points[chosen])[1]
    for _ in range(1, min(k, len(points))):
        chosen.append(int(np.argmax(nearest_seed_d2)))
        diff = points - points[chosen[-1]]
        nearest_seed_d2 = np.minimum(nearest_seed_d2, _dot(diff, diff))
    chosen += [chosen[0]] * (k - len(chosen))
    return points[chosen].copy()


def fill_empty_clusters(points: np.ndarray, means: np.ndarray, labels: np.ndarray, d2: np.ndarray) -> None:
    """Step (b), in place: each empty cluster, in index order, takes the point farthest (squared
    distance to its own mean, ties: lowest point index) from its mean among clusters of >= 2 points."""
    counts = np.bincount(labels, minlength=len(means))
    for empty in np.flatnonzero(counts == 0):  # filling one never empties another
        eligible = counts[labels] >= 2
        if not eligible.any():
            return
        i = int(np.argmax(np.where(eligible, d2, -1.0)))
        counts[labels[i]] -= 1
        labels[i], counts[empty] = empty, 1
        diff = points[i] - means[empty]
        d2[i] = _dot(diff, diff)


def kmeans_continuous(
    points: np.ndarray, previous_means: np.ndarray | None, k: int, max_iterations: int, tolerance: float
) -> KMeansResult:
    """Continuous k-means (eq. 8, Remark 4) over the ROI points in raster order. Starts from the
    previous frame's means, or seeds (seed_means) when there are none or their number is not k.
    No points: the means are kept and nothing is labelled."""
    if len(points) == 0:
        return KMeansResult(np.empty(0, dtype=np.int64), previous_means, 0)
    if previous_means is None or len(previous_means) != k:
        means = seed_means(points, k)
    else:
        means = np.array(previous_means, dtype=np.float64)
    for iteration in range(1, max_iterations + 1):
        labels, d2 = nearest_index(points, means)  # (a)
        fill_empty_clusters(points, means, labels, d2)  # (b)
        centroids, counts = _centroids(points, labels, k)  # (c)
        new_means = np.where(counts[:, None] > 0, centroids, means)
        moved = _norm(new_means - means).max()
        means = new_means
        if moved <= tolerance:  # (d)
            break
    return KMeansResult(labels, means, iteration)


# --- stages 5-6: self-identification ------------------------------------------------------------


def robot_superpixels(labels: np.ndarray, d: np.ndarray, k: int, threshold: float) -> np.ndarray:
    """Eq. 9: (k,) bool, superpixel i is robot iff min over its points of d(p) < d_TH (an empty
    superpixel is not)."""
    min_d = np.full(k, np.inf)
    np.minimum.at(min_d, labels, d)
    return min_d < threshold


def update_spheres(
    points: np.ndarray,
    k_star: np.ndarray,
    centres: np.ndarray,
    previous_radii: np.ndarray,
    filter_factor: float,
    min_points: int,
    radius_quantile: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Model update law (§3.3.3, eq. 10): robot points `points` join their nearest sphere k*(p);
    a sphere with n_k >= T_k gets r_k = the ceil(q n_k)-th smallest |p - x_k| (q = 1: the paper's
    max) and r*(t) = k_fr r*(t-1) + (1 - k_fr) r_k, the others keep r*(t-1). Returns (filtered
    radii, n_k)."""
    counts = np.bincount(k_star, minlength=len(centres))
    distance = _norm(points - centres[k_star])
    order = np.lexsort((distance, k_star))  # by sphere, then by distance
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.clip(np.ceil(radius_quantile * counts), 1, None).astype(np.int64)
    has = counts > 0
    raw = np.zeros(len(centres))
    raw[has] = distance[order][start[has] + rank[has] - 1]
    update = counts >= min_points
    radii = np.where(update, filter_factor * previous_radii + (1.0 - filter_factor) * raw, previous_radii)
    return radii, counts


# --- stages 7-8: object to operate and obstacles ------------------------------------------------


def classify_superpixels(
    means: np.ndarray,
    sizes: np.ndarray,
    is_robot: np.ndarray,
    skeleton: SkeletonFrame,
    object_radius: float,
    obstacle_radius: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 11-12: (superpixel labels int8, obstacle arms uint8 bit 0 left, bit 1 right). Non-robot,
    non-empty superpixels with |mu - end-effector| < d_pd for either end-effector are the object;
    the rest with d_a(mu) < d_obs are obstacles of arm a (possibly both); the others are 'other'."""
    labels = np.full(len(means), SUPERPIXEL_EMPTY, dtype=np.int8)
    nonempty = sizes > 0
    labels[nonempty] = LABEL_OTHER
    labels[nonempty & is_robot] = LABEL_ROBOT
    surrounding = nonempty & ~is_robot
    ee = skeleton.end_effectors_camera
    near_ee = np.min([_norm(means - ee[e]) for e in range(len(ee))], axis=0) < object_radius  # eq. 11
    is_object = surrounding & near_ee
    labels[is_object] = LABEL_OBJECT
    obstacle_arms = np.zeros(len(means), dtype=np.uint8)
    for bit, arm in enumerate(ARMS):
        d_arm = distance_to_segments(means, *arm_segments(skeleton, arm))[0]
        obstacle_arms[surrounding & ~is_object & (d_arm < obstacle_radius)] |= np.uint8(1 << bit)  # eq. 12
    labels[obstacle_arms > 0] = LABEL_OBSTACLE
    return labels, obstacle_arms


# --- stage 9: collision pair (§3.5, eq. 13) -----------------------------------------------------


def sphere_distances(
    points: np.ndarray, centres: np.ndarray, radii: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance of each point to the sphere model: (min_k |p - x_k| - r*_k, the minimising k (ties:
    lowest), the point of that sphere's surface towards p)."""
    diff = points[:, None, :] - centres[None, :, :]
    delta = _norm(diff) - radii[None, :]
    k = np.argmin(delta, axis=1)
    return delta[np.arange(len(points)), k], k, surface_points(points, centres[k], radii[k])


def neighbourhood_distances(
    points: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The previous method's robot (radius-R neighbourhood of the segments): (d_a(p) - R, nearest
    segment, its nearest point moved R towards p)."""
    d, segment = distance_to_segments(points, starts, ends)
    closest = nearest_segment_point(points, starts[segment], ends[segment])
    return d - radius, segment, surface_points(points, closest, np.full(len(points), radius))


Measure = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class CollisionPair:
    p_obstacle: np.ndarray  # (3,)
    p_robot: np.ndarray  # (3,)
    distance: float
    part: int  # the sphere (or segment) of the robot model that gave p_robot


def collision_pair(points: np.ndarray, measure: Measure) -> CollisionPair:
    """§3.5: the obstacle point nearest the robot model (ties: lowest raster index), with its
    robot-side point; `measure` is sphere_distances or neighbourhood_distances bound to a model."""
    delta, part, robot = measure(points)
    i = int(np.argmin(delta))
    return CollisionPair(points[i].copy(), robot[i].copy(), float(delta[i]), int(part[i]))


def filter_collision(previous: np.ndarray | None, p_co: np.ndarray, filter_factor: float) -> np.ndarray:
    """Eq. 13: p*(t) = k_fo p*(t-1) + (1 - k_fo) p_co(t); p_co(t) itself without a previous p*."""
    if previous is None:
        return p_co.copy()
    return filter_factor * previous + (1.0 - filter_factor) * p_co


# --- the pipeline -------------------------------------------------------------------------------


class _Stopwatch:
    """Per-stage wall times in ms (time.perf_counter): lap(stage) closes the stage begun at the
    previous lap; total() records the whole step."""

    def __init__(self) -> None:
        self.start = self.last = time.perf_counter()
        self.timings_ms: dict[str, float] = {}

    def __call__(self, stage: str) -> None:
        now = time.perf_counter()
        self.timings_ms[stage] = (now - self.last) * 1e3
        self.last = now

    def total(self) -> None:
        self.timings_ms["total"] = (time.perf_counter() - self.start) * 1e3


class ReferencePipeline:
    """The whole per-frame pipeline (docs/pipeline.md) with its state across frames: the k-means
    means, the sphere radii and each arm's filtered collision point."""

    def __init__(self, config: GuardConfig, robot: Robot, T_camera_base: np.ndarray):
        T = np.asarray(T_camera_base, dtype=np.float64)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            raise ValueError(f"T_camera_base must be a finite 4x4 matrix, got shape {T.shape}")
        if config.method.name not in ("proposed", "previous"):
            raise ValueError(
                f"the numpy reference implements the paper's method ('proposed') and the previous one, "
                f"not method.name = {config.method.name!r}"
            )
        self.config = config
        self.robot = robot
        self.skeleton = ReferenceSkeleton(
            robot.urdf_path, robot.skeleton.spec, robot.skeleton.spacing_m, robot.joint_names
        )
        self.T_camera_base = T
        self.reset()

    def reset(self) -> None:
        """Forget the means, radii and filtered collision points."""
        self.means: np.ndarray | None = None
        self.radii: np.ndarray | None = None
        self.filtered: dict[str, np.ndarray | None] = {arm: None for arm in ARMS}
        self.last_iterations = 0

    def _validate(self, depth: np.ndarray, q: np.ndarray) -> np.ndarray:
        cam = self.config.camera
        if not isinstance(depth, np.ndarray) or depth.dtype != np.uint16 or depth.shape != (cam.height, cam.width):
            got = (
                f"{depth.dtype} array of shape {depth.shape}" if isinstance(depth, np.ndarray) else type(depth).__name__
            )
            raise ValueError(f"depth must be a uint16 array of shape ({cam.height}, {cam.width}), got {got}")
        q = np.asarray(q)
        n = len(self.robot.joint_names)
        if q.dtype != np.float64 or q.shape != (n,):
            raise ValueError(f"q must be a float64 vector of {n} joint positions, got {q.dtype} of shape {q.shape}")
        if not np.isfinite(q).all():
            raise ValueError(f"q must be finite, got {q.tolist()}")
        return q

    def step(self, depth: np.ndarray, q: np.ndarray, t: float, index: int = 0) -> FrameResult:
        """One frame: depth (H, W) uint16, q (joint_names order) float64; ValueError if malformed."""
        lap = _Stopwatch()
        q = self._validate(depth, q)
        cfg = self.config
        skeleton = self.skeleton.compute(q, self.T_camera_base)  # stage 1 (eq. 2, 3, 5)
        lap("skeleton")
        points, pixels = cloud_from_depth(depth, cfg.camera)  # stage 2 (eq. 1)
        in_roi, d = roi(points, skeleton.segment_start_camera, skeleton.segment_end_camera, cfg.roi.radius_m)
        roi_points, roi_pixels, roi_d = points[in_roi], pixels[in_roi], d[in_roi]
        if cfg.method.name == "proposed":
            k_star = nearest_index(roi_points, skeleton.points_camera)[0]  # k*(p), for the sphere model
            lap("roi")
            stages = self._proposed(skeleton, roi_points, roi_pixels, roi_d, k_star, lap)
        else:
            lap("roi")
            stages = self._previous(skeleton, roi_points, roi_pixels, roi_d, lap)
        lap.total()
        return FrameResult(
            index=index,
            t=float(t),
            sphere_centres_camera=skeleton.points_camera.copy(),
            valid_points=len(points),
            roi_points=len(roi_points),
            timings_ms=lap.timings_ms,
            **stages,
        )

    def _proposed(self, skeleton, roi_points, roi_pixels, roi_d, k_star, lap) -> dict:
        """Stages 4-9 of the proposed method; the FrameResult fields they fill."""
        cfg = self.config
        k = cfg.superpixels.count
        # Stage 4: continuous k-means (eq. 8, Remark 4).
        km = kmeans_continuous(roi_points, self.means, k, cfg.superpixels.max_iterations, cfg.superpixels.tolerance_m)
        self.means, self.last_iterations = km.means, km.iterations
        means = np.full((k, 3), np.nan) if km.means is None else km.means.copy()
        sizes = np.bincount(km.labels, minlength=k)
        lap("superpixels")
        # Stage 5: robot superpixels (eq. 9); stage 6: sphere model (eq. 10).
        is_robot = robot_superpixels(km.labels, roi_d, k, cfg.self_identification.robot_threshold_m)
        on_robot = is_robot[km.labels]
        K = len(skeleton.points_camera)
        if self.radii is None or len(self.radii) != K:
            self.radii = np.full(K, cfg.sphere_model.initial_radius_m)
        self.radii, counts = update_spheres(
            roi_points[on_robot],
            k_star[on_robot],
            skeleton.points_camera,
            self.radii,
            cfg.sphere_model.filter_factor,
            cfg.sphere_model.min_points,
            cfg.sphere_model.radius_quantile,
        )
        lap("self_identification")
        # Stages 7-8: object to operate (eq. 11) and obstacles (eq. 12), pixel labels.
        sp_labels, sp_arms = classify_superpixels(
            means, sizes, is_robot, skeleton, cfg.obstacles.object_radius_m, cfg.obstacles.obstacle_radius_m
        )
        labels = self._label_image(roi_pixels, sp_labels[km.labels].astype(np.uint8))
        lap("obstacles")
        # Stage 9: collision pair per arm (§3.5, eq. 13) against the arm's spheres.
        arms = {}
        for bit, arm in enumerate(ARMS):
            spheres = arm_spheres(skeleton, arm)
            obstacle = roi_points[(sp_arms[km.labels] & (1 << bit)) > 0]
            measure = partial(sphere_distances, centres=skeleton.points_camera[spheres], radii=self.radii[spheres])
            arms[arm] = self._arm_result(arm, obstacle, measure, spheres)
        lap("collision")
        return dict(
            labels=labels,
            superpixel_means_camera=means,
            superpixel_labels=sp_labels,
            superpixel_sizes=sizes,
            superpixel_obstacle_arms=sp_arms,
            sphere_radii=self.radii.copy(),
            sphere_counts=counts,
            arms=arms,
            robot_points=int(on_robot.sum()),
        )

    def _previous(self, skeleton, roi_points, roi_pixels, roi_d, lap) -> dict:
        """The previous method (paper ref. [15]): the radius-R neighbourhood of the skeleton is robot,
        the rest of the ROI within r_ROI of an arm's movable links is that arm's obstacle. Returns
        the FrameResult fields it fills (no superpixels, no sphere model)."""
        cfg = self.config
        radius = cfg.method.previous_radius_m
        lap("superpixels")
        is_robot = roi_d < radius
        lap("self_identification")
        segments = {arm: arm_segments(skeleton, arm) for arm in ARMS}
        obstacle_of = {
            arm: ~is_robot & (distance_to_segments(roi_points, *segments[arm])[0] < cfg.roi.radius_m) for arm in ARMS
        }
        point_labels = np.full(len(roi_points), LABEL_OTHER, dtype=np.uint8)
        point_labels[is_robot] = LABEL_ROBOT
        point_labels[obstacle_of["left"] | obstacle_of["right"]] = LABEL_OBSTACLE
        labels = self._label_image(roi_pixels, point_labels)
        lap("obstacles")
        arms = {}
        for arm in ARMS:
            measure = partial(neighbourhood_distances, starts=segments[arm][0], ends=segments[arm][1], radius=radius)
            arms[arm] = self._arm_result(arm, roi_points[obstacle_of[arm]], measure, None)
        lap("collision")
        K = len(skeleton.points_camera)
        return dict(
            labels=labels,
            superpixel_means_camera=np.empty((0, 3)),
            superpixel_labels=np.empty(0, dtype=np.int8),
            superpixel_sizes=np.empty(0, dtype=np.int64),
            superpixel_obstacle_arms=np.empty(0, dtype=np.uint8),
            sphere_radii=np.zeros(K),
            sphere_counts=np.zeros(K, dtype=np.int64),
            arms=arms,
            robot_points=int(is_robot.sum()),
        )

    def _label_image(self, roi_pixels: np.ndarray, point_labels: np.ndarray) -> np.ndarray:
        cam = self.config.camera
        labels = np.full(cam.height * cam.width, LABEL_NONE, dtype=np.uint8)
        labels[roi_pixels] = point_labels
        return labels.reshape(cam.height, cam.width)

    def _arm_result(self, arm: str, obstacle: np.ndarray, measure: Measure, spheres: np.ndarray | None) -> ArmResult:
        """Raw pair, filtered obstacle point (eq. 13) and the filtered pair against the same model;
        no obstacle points: null, and the arm's filter is cleared."""
        if len(obstacle) == 0:
            self.filtered[arm] = None
            return ArmResult()
        raw = collision_pair(obstacle, measure)
        p_star = filter_collision(self.filtered[arm], raw.p_obstacle, self.config.collision.filter_factor)
        self.filtered[arm] = p_star
        filtered = collision_pair(p_star[None, :], measure)
        return ArmResult(
            distance=filtered.distance,
            distance_raw=raw.distance,
            p_robot_camera=filtered.p_robot,
            p_obstacle_camera=p_star.copy(),
            p_robot_raw_camera=raw.p_robot,
            p_obstacle_raw_camera=raw.p_obstacle,
            sphere=None if spheres is None else int(spheres[filtered.part]),
            obstacle_points=len(obstacle),
        )
