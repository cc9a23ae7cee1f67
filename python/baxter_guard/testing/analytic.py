"""An exact, mesh-free scene renderer for tests: depth images ray-cast in closed form.

The scene is made of primitives in the camera frame (optical frame, x right, y down, z forward):
robot capsules around skeleton segments, obstacle spheres (a "hand"), boxes (an object held near
an end-effector) and an optional background plane (a wall). The camera is the pinhole of eq. 1:
pixel (u, v) (u = column, v = row) looks along d(u, v) = ((u − cx)/fx, (v − cy)/fy, 1) from the
origin. Because d_z = 1, the ray parameter t of a hit p = t·d *is* its depth z, so every
intersection below solves for z directly.

Each primitive is intersected with all rays of the pixels its projection can cover (a
conservative pixel window from its bounding spheres), vectorised in numpy; a z-buffer keeps the
nearest positive hit, ties going to the primitive drawn first (robot, obstacles, objects,
background, each in list order). Hits behind the camera (t ≤ 0) are ignored. A camera inside a
primitive sees that primitive's far surface (the smallest positive root), which is rarely wanted.

Occlusion is geometric: a hit nearer than `min_depth_m` or farther than `max_depth_m` still hides
what lies behind it, as on a real Kinect, but reads 0 in the depth image (and is not "visible").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..config import CameraConfig
from ..kinematics import SkeletonFrame
from ..result import LABEL_NONE, LABEL_OBJECT, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT

# Per-pixel kind codes: the LABEL_* codes of docs/formats.md, with the background plane as "other" (4).
KIND_NONE, KIND_ROBOT, KIND_OBSTACLE, KIND_OBJECT, KIND_BACKGROUND = (
    LABEL_NONE,
    LABEL_ROBOT,
    LABEL_OBSTACLE,
    LABEL_OBJECT,
    LABEL_OTHER,
)

ARM_BODY, ARM_LEFT, ARM_RIGHT = 0, 1, 2  # the values of kinematics.Arm / SkeletonFrame.segment_arm


def _vec3(value, what: str) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64).reshape(-1)
    if v.shape != (3,) or not np.isfinite(v).all():
        raise ValueError(f"{what} must be 3 finite numbers, got {value!r}")
    return v


def _positive(value, what: str) -> float:
    r = float(value)
    if not (np.isfinite(r) and r > 0):
        raise ValueError(f"{what} must be positive, got {value!r}")
    return r


# --------------------------------------------------------------------------------------------
# Primitives (camera frame, metres)


@dataclass
class Capsule:
    """A cylinder of `radius` around the segment start→end, closed by hemispherical caps: the
    set of points within `radius` of the segment."""

    start: np.ndarray
    end: np.ndarray
    radius: float
    arm: int  # 0 body, 1 left, 2 right (SkeletonFrame.segment_arm)
    segment: int = -1  # index of the skeleton segment it was made from, -1 if none

    def __post_init__(self) -> None:
        self.start = _vec3(self.start, "Capsule.start")
        self.end = _vec3(self.end, "Capsule.end")
        self.radius = _positive(self.radius, "Capsule.radius")
        self.arm = int(self.arm)
        self.segment = int(self.segment)


@dataclass
class Sphere:
    centre: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        self.centre = _vec3(self.centre, "Sphere.centre")
        self.radius = _positive(self.radius, "Sphere.radius")


@dataclass
class Box:
    """An oriented box: points c + R·b with |b_i| ≤ half_extents_i; the columns of `rotation`
    are the box axes in the camera frame (identity: axis-aligned)."""

    centre: np.ndarray
    rotation: np.ndarray  # np.eye(3) for an axis-aligned box
    half_extents: np.ndarray

    def __post_init__(self) -> None:
        self.centre = _vec3(self.centre, "Box.centre")
        R = np.asarray(self.rotation, dtype=np.float64)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise ValueError("Box.rotation must be a 3x3 rotation matrix")
        self.rotation = R
        h = _vec3(self.half_extents, "Box.half_extents")
        if (h <= 0).any():
            raise ValueError(f"Box.half_extents must be positive, got {h}")
        self.half_extents = h


@dataclass
class Plane:
    """The plane through `point` with `normal` (normalised on construction; either side is seen)."""

    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        self.point = _vec3(self.point, "Plane.point")
        n = _vec3(self.normal, "Plane.normal")
        if np.linalg.norm(n) < 1e-12:
            raise ValueError("Plane.normal must not be zero")
        self.normal = n / np.linalg.norm(n)


@dataclass
class AnalyticScene:
    robot: list[Capsule] = field(default_factory=list)
    obstacles: list[Sphere] = field(default_factory=list)
    objects: list[Box] = field(default_factory=list)
    background: Plane | None = None


@dataclass
class RenderedScene:
    depth: np.ndarray  # (H, W) uint16 depth units (mm by default); 0 = no hit or out of range
    z_m: np.ndarray  # (H, W) float64 exact depth of the nearest hit, nan where none
    kind: np.ndarray  # (H, W) uint8 KIND_* (= result.LABEL_*, background = 4)
    primitive: np.ndarray  # (H, W) int32 index of the hit primitive within its list, -1 none

    @property
    def valid(self) -> np.ndarray:
        """Pixels with a depth reading (a hit within [min_depth_m, max_depth_m])."""
        return self.depth > 0


def robot_capsules(
    skeleton: SkeletonFrame,
    radius: float | np.ndarray,
    segments: Sequence[int] | np.ndarray | None = None,
) -> list[Capsule]:
    """Capsules around skeleton segments (camera frame), arm taken from `segment_arm`.

    `radius`: one radius for all, or an array with one radius per skeleton segment (length S,
    indexed by segment index even when only some segments are chosen). `segments`: None for all,
    a boolean mask of length S (e.g. `skeleton.segment_movable`) or segment indices."""
    n = len(skeleton.segment_arm)
    if segments is None:
        chosen = np.arange(n)
    else:
        sel = np.asarray(segments)
        if sel.dtype == bool:
            if sel.shape != (n,):
                raise ValueError(f"segment mask of shape {sel.shape} for {n} segments")
            chosen = np.flatnonzero(sel)
        else:
            chosen = sel.astype(np.int64).reshape(-1)
            if ((chosen < 0) | (chosen >= n)).any():
                raise ValueError(f"segment indices {chosen} out of range for {n} segments")
    radii = np.asarray(radius, dtype=np.float64)
    if radii.ndim == 0:
        radii = np.full(n, float(radii))
    elif radii.shape != (n,):
        raise ValueError(f"radius must be a scalar or one value per segment ({n}), got shape {radii.shape}")
    return [
        Capsule(
            skeleton.segment_start_camera[s],
            skeleton.segment_end_camera[s],
            radii[s],
            int(skeleton.segment_arm[s]),
            int(s),
        )
        for s in chosen
    ]


# --------------------------------------------------------------------------------------------
# Rays and pixel windows


@dataclass
class _Rays:
    """The rays of a rectangular pixel window: d = (dx, dy, 1) (eq. 1), broadcast (h,1)×(1,w)."""

    rows: slice
    cols: slice
    dx: np.ndarray  # (1, w)
    dy: np.ndarray  # (h, 1)
    dd: np.ndarray  # (h, w) d·d


def _rays(camera: CameraConfig, rows: slice, cols: slice) -> _Rays:
    u = np.arange(cols.start, cols.stop, dtype=np.float64)
    v = np.arange(rows.start, rows.stop, dtype=np.float64)
    dx = ((u - camera.cx) / camera.fx)[None, :]  # eq. 1: x = (u − cx) z / fx
    dy = ((v - camera.cy) / camera.fy)[:, None]  # eq. 1: y = (v − cy) z / fy
    return _Rays(rows, cols, dx, dy, dx * dx + dy * dy + 1.0)


_Window = tuple[slice, slice]


def _full(camera: CameraConfig) -> _Window:
    return slice(0, camera.height), slice(0, camera.width)


def _axis_range(c: float, cz: float, r: float) -> tuple[float, float]:
    """Range of x/z over a ball of radius r centred (c, ·, cz) with cz > r: the slopes k of the
    two planes x = k·z tangent to it, k²(cz² − r²) − 2k·c·cz + c² − r² = 0."""
    den = cz * cz - r * r
    s = r * np.sqrt(c * c + den)
    return (c * cz - s) / den, (c * cz + s) / den


_Bounds = tuple[int, int, int, int]  # u0, u1, v0, v1 (ends exclusive), not clipped to the image


def _ball_bounds(centre: np.ndarray, r: float, camera: CameraConfig) -> _Bounds:
    """Pixel bounds of a ball wholly in front of the camera (cz > r), with a 1-pixel margin."""
    cx, cy, cz = centre
    kx0, kx1 = _axis_range(cx, cz, r)
    ky0, ky1 = _axis_range(cy, cz, r)
    return (
        int(np.floor(camera.fx * kx0 + camera.cx)) - 1,
        int(np.ceil(camera.fx * kx1 + camera.cx)) + 2,
        int(np.floor(camera.fy * ky0 + camera.cy)) - 1,
        int(np.ceil(camera.fy * ky1 + camera.cy)) + 2,
    )


def _clip(bounds: _Bounds, camera: CameraConfig) -> _Window | None:
    u0, u1 = max(bounds[0], 0), min(bounds[1], camera.width)
    v0, v1 = max(bounds[2], 0), min(bounds[3], camera.height)
    return None if u0 >= u1 or v0 >= v1 else (slice(v0, v1), slice(u0, u1))


def _ball_window(centre: np.ndarray, r: float, camera: CameraConfig) -> _Window | None:
    """Pixels whose rays can hit a ball, None if none can."""
    if centre[2] + r <= 0:
        return None  # entirely behind the camera
    if centre[2] - r <= 1e-9:
        return _full(camera)  # reaches the camera plane: no finite projection
    return _clip(_ball_bounds(centre, r, camera), camera)


def _capsule_window(cap: Capsule, camera: CameraConfig) -> _Window | None:
    """For a capsule wholly in front of the camera, perspective maps the convex hull of the two
    end balls onto the hull of their images, so the union of the balls' *unclipped* bounds
    bounds it (an end ball off the image does not mean its half of the capsule is). A capsule
    reaching the camera plane can cover pixels neither ball does: then all pixels, or none."""
    if min(cap.start[2], cap.end[2]) - cap.radius <= 1e-9:
        return None if max(cap.start[2], cap.end[2]) + cap.radius <= 0 else _full(camera)
    a, b = _ball_bounds(cap.start, cap.radius, camera), _ball_bounds(cap.end, cap.radius, camera)
    return _clip((min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])), camera)


def _box_window(box: Box, camera: CameraConfig) -> _Window | None:
    return _ball_window(box.centre, float(np.linalg.norm(box.half_extents)), camera)


# --------------------------------------------------------------------------------------------
# Ray–primitive intersections: the depth z (= t) of the nearest positive hit, inf where none


def _nearest_positive(t0: np.ndarray, t1: np.ndarray, ok0: np.ndarray, ok1: np.ndarray) -> np.ndarray:
    """Smallest positive of two roots t0 ≤ t1, each usable where its mask holds."""
    ok0 = ok0 & (t0 > 0)
    ok1 = ok1 & (t1 > 0)
    return np.where(ok0, t0, np.where(ok1, t1, np.inf))


def _hit_sphere(rays: _Rays, c: np.ndarray, r: float) -> np.ndarray:
    """‖t·d − c‖² = r²: (d·d)t² − 2(d·c)t + (c·c − r²) = 0."""
    b = rays.dx * c[0] + rays.dy * c[1] + c[2]
    disc = b * b - rays.dd * (c @ c - r * r)
    hit = disc >= 0
    s = np.sqrt(np.where(hit, disc, 0.0))
    return _nearest_positive((b - s) / rays.dd, (b + s) / rays.dd, hit, hit)


def _hit_cylinder(rays: _Rays, a: np.ndarray, w: np.ndarray, length: float, r: float) -> np.ndarray:
    """Lateral surface of the cylinder of radius r around a + s·w, 0 ≤ s ≤ length (w unit):
    in the plane perpendicular to w, ‖t·d⊥ − a⊥‖² = r²; then the axial range check on s."""
    dw = rays.dx * w[0] + rays.dy * w[1] + w[2]  # d·w
    aw = a @ w
    a_perp = a - aw * w
    p0, p1, p2 = rays.dx - dw * w[0], rays.dy - dw * w[1], 1.0 - dw * w[2]  # d⊥, no cancellation in A
    A = p0 * p0 + p1 * p1 + p2 * p2
    B = p0 * a_perp[0] + p1 * a_perp[1] + p2 * a_perp[2]
    C = a_perp @ a_perp - r * r
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = B * B - A * C
        hit = (disc >= 0) & (A > 1e-300)
        s = np.sqrt(np.where(hit, disc, 0.0))
        A_safe = np.where(hit, A, 1.0)
        t0, t1 = (B - s) / A_safe, (B + s) / A_safe
    s0, s1 = t0 * dw - aw, t1 * dw - aw  # axial coordinate of the hit
    return _nearest_positive(t0, t1, hit & (s0 >= 0) & (s0 <= length), hit & (s1 >= 0) & (s1 <= length))


def _hit_capsule(rays: _Rays, cap: Capsule) -> np.ndarray:
    """A capsule is the union of the finite solid cylinder and the two end balls, and the flat
    cylinder ends lie inside the balls, so the first entry is the nearest of the lateral
    surface (within the axial range) and the two cap spheres."""
    t = np.minimum(_hit_sphere(rays, cap.start, cap.radius), _hit_sphere(rays, cap.end, cap.radius))
    axis = cap.end - cap.start
    length = float(np.linalg.norm(axis))
    if length > 1e-12:
        t = np.minimum(t, _hit_cylinder(rays, cap.start, axis / length, length, cap.radius))
    return t


def _hit_box(rays: _Rays, box: Box) -> np.ndarray:
    """Slab method in the box frame: origin o' = Rᵀ(0 − c), direction d' = Rᵀd."""
    R, h = box.rotation, box.half_extents
    o = -(R.T @ box.centre)
    t_near = np.full(rays.dd.shape, -np.inf)
    t_far = np.full(rays.dd.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(3):
            di = rays.dx * R[0, i] + rays.dy * R[1, i] + R[2, i]
            ta, tb = (-h[i] - o[i]) / di, (h[i] - o[i]) / di  # ±inf for rays parallel to the slab
            t_near = np.fmax(t_near, np.fmin(ta, tb))  # fmin/fmax skip the nan of 0/0
            t_far = np.fmin(t_far, np.fmax(ta, tb))
    hit = t_near <= t_far
    return _nearest_positive(t_near, t_far, hit, hit)


def _hit_plane(rays: _Rays, plane: Plane) -> np.ndarray:
    """n·(t·d − p0) = 0 ⇒ t = (n·p0)/(n·d)."""
    n = plane.normal
    nd = rays.dx * n[0] + rays.dy * n[1] + n[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (n @ plane.point) / nd
    return np.where((nd != 0) & (t > 0), t, np.inf)


# --------------------------------------------------------------------------------------------
# Rendering


def render(scene: AnalyticScene, camera: CameraConfig) -> RenderedScene:
    """Ray-cast the scene through every pixel (eq. 1); nearest positive hit wins."""
    H, W = camera.height, camera.width
    zbuf = np.full((H, W), np.inf)
    kind = np.zeros((H, W), dtype=np.uint8)
    primitive = np.full((H, W), -1, dtype=np.int32)

    def draw(window: _Window | None, hit, code: int, index: int) -> None:
        if window is None:
            return
        rays = _rays(camera, *window)
        t = hit(rays)
        z, k, p = zbuf[window], kind[window], primitive[window]  # views
        closer = t < z  # strict: ties keep the primitive drawn first
        z[closer] = t[closer]
        k[closer] = code
        p[closer] = index

    for i, cap in enumerate(scene.robot):
        draw(_capsule_window(cap, camera), lambda r, c=cap: _hit_capsule(r, c), KIND_ROBOT, i)
    for i, sph in enumerate(scene.obstacles):
        draw(
            _ball_window(sph.centre, sph.radius, camera),
            lambda r, s=sph: _hit_sphere(r, s.centre, s.radius),
            KIND_OBSTACLE,
            i,
        )
    for i, box in enumerate(scene.objects):
        draw(_box_window(box, camera), lambda r, b=box: _hit_box(r, b), KIND_OBJECT, i)
    if scene.background is not None:
        draw(_full(camera), lambda r: _hit_plane(r, scene.background), KIND_BACKGROUND, 0)

    hit = np.isfinite(zbuf)
    z_m = np.where(hit, zbuf, np.nan)
    with np.errstate(invalid="ignore"):
        units = np.rint(np.where(hit, zbuf, 0.0) / camera.depth_unit_m)
        in_range = (
            hit & (zbuf >= camera.min_depth_m) & (zbuf <= camera.max_depth_m) & (units <= np.iinfo(np.uint16).max)
        )
    depth = np.where(in_range, units, 0).astype(np.uint16)
    return RenderedScene(depth=depth, z_m=z_m, kind=kind, primitive=primitive)


def visible_points(
    rendered: RenderedScene,
    camera: CameraConfig,
    kind: int,
    primitive: int | None = None,
    valid_only: bool = True,
) -> np.ndarray:
    """Camera-frame points (N, 3), raster order, of the pixels of `kind` (and optionally of one
    primitive of that kind), from the exact z_m via eq. 1. `valid_only`: only pixels with a
    depth reading (the sensor sees them); False also gives out-of-range hits."""
    mask = rendered.kind == kind
    if primitive is not None:
        mask &= rendered.primitive == primitive
    if valid_only:
        mask &= rendered.valid
    v, u = np.nonzero(mask)
    z = rendered.z_m[v, u]
    return np.column_stack([(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z])  # eq. 1


# --------------------------------------------------------------------------------------------
# True distances


def closest_on_segments(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Closest points (N, S, 3) on each segment start→end (S, 3) to each point (N, 3)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)[:, None, :]
    a, b = np.asarray(starts, dtype=np.float64).reshape(-1, 3), np.asarray(ends, dtype=np.float64).reshape(-1, 3)
    ab = b - a
    ll = np.einsum("ij,ij->i", ab, ab)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.einsum("nsj,sj->ns", p - a, ab) / ll
    s = np.clip(np.where(ll > 0, s, 0.0), 0.0, 1.0)
    return a + s[..., None] * ab


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.array([1.0, 0.0, 0.0])  # on the axis: any direction is closest


def true_arm_distance(
    scene: AnalyticScene, arm: int, points_camera: np.ndarray | None = None
) -> tuple[float, np.ndarray, np.ndarray]:
    """(distance, p_obstacle, p_robot): the least distance from the obstacle spheres' surfaces,
    or from the given points (e.g. `visible_points(..., KIND_OBSTACLE)`), to the surface of
    `arm`'s capsules, with the two closest points (camera frame). Sphere vs capsule in closed
    form: dist(centre, segment) − r_capsule − r_sphere (negative when they intersect). Ties go
    to the lowest index. No obstacles / no points: (inf, nan·3, nan·3)."""
    caps = [c for c in scene.robot if c.arm == int(arm)]
    if not caps:
        raise ValueError(f"the scene has no capsules of arm {int(arm)}")
    starts = np.array([c.start for c in caps])
    ends = np.array([c.end for c in caps])
    r_cap = np.array([c.radius for c in caps])
    if points_camera is None:
        centres = np.array([s.centre for s in scene.obstacles]).reshape(-1, 3)
        r_obs = np.array([s.radius for s in scene.obstacles])
    else:
        centres = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        r_obs = np.zeros(len(centres))
    nan3 = np.full(3, np.nan)
    if len(centres) == 0:
        return float("inf"), nan3, nan3.copy()
    q = closest_on_segments(centres, starts, ends)  # (N, C, 3)
    d = np.linalg.norm(centres[:, None, :] - q, axis=2) - r_cap[None, :] - r_obs[:, None]
    i, k = np.unravel_index(int(np.argmin(d)), d.shape)
    n = _unit(centres[i] - q[i, k])
    return float(d[i, k]), centres[i] - r_obs[i] * n, q[i, k] + r_cap[k] * n
