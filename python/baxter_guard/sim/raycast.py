"""Ray casting of triangle-mesh bodies with embree (through embreex).

Every body's mesh gets one embree BVH, built in the body's own frame when a scene first holds
it and kept while the mesh object lives (`SURFACES`). A `PreparedScene` only places those BVHs
for one frame, T_camera_body = T_camera_base · T_base_body: each ray is moved into the frame of
every body it can reach, and its first hit is the nearest over those bodies. What a ray can
reach is bounded per body: camera rays are cast at a body only inside the pixel window its
bounding box projects to, other rays only if they pass through its bounding sphere.

Camera rays (optical frame: x right, y down, z forward) follow the pinhole of eq. 1: pixel
(u, v) looks from the origin along d = ((u + du − cx)/fx, (v + dv − cy)/fy, 1), so the ray
parameter of a hit is its depth z. Embree (float32) only picks a body's first triangle hit; the
ray parameter and the face normal are recomputed in float64 from that triangle's plane (in the
body frame: a rigid motion keeps the ray parameter). A hit on a degenerate triangle counts as a
miss of that body. Visibility between points (`visible_from`, the projector's shadows) is
embree's float32 occlusion test.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from ..config import CameraConfig
from .meshes import Body, rigid_transform

_CULL_CHUNK_RAYS = 1 << 16  # rays per block of the bounding-sphere test (bodies × rays temporaries)


@dataclass
class DepthHits:
    """The first hit of every pixel's ray (camera frame); NaN / −1 where the ray missed."""

    depth_m: np.ndarray  # (H, W) float64 z of the hit point
    body: np.ndarray  # (H, W) int64 index into the bodies list, -1 on a miss
    point_camera: np.ndarray  # (H, W, 3) float64
    normal_camera: np.ndarray  # (H, W, 3) float64 unit face normal, facing the ray's origin
    incidence_rad: np.ndarray  # (H, W) angle between the viewing ray and the normal

    @property
    def hit(self) -> np.ndarray:
        return self.body >= 0


def _embree_scene(vertices: np.ndarray, faces: np.ndarray):
    try:
        from embreex.mesh_construction import TriangleMesh
        from embreex.rtcore_scene import EmbreeScene
    except ImportError as e:
        raise RuntimeError(
            f"the simulator needs embree ray casting, but embreex is unavailable ({e}); "
            "install embreex (pip install embreex)"
        ) from None
    scene = EmbreeScene()
    TriangleMesh(
        scene=scene,
        vertices=np.ascontiguousarray(vertices, dtype=np.float32),
        indices=np.ascontiguousarray(faces, dtype=np.int32),
    )
    scene.run(
        np.zeros((1, 3), dtype=np.float32), np.ones((1, 3), dtype=np.float32)
    )  # embreex builds the BVH on the first query
    return scene


class _Surface:
    """A mesh's embree BVH (float32), triangle planes (float64), bounding box and bounding
    sphere, all in the mesh's own frame."""

    def __init__(self, mesh: trimesh.Trimesh):
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        self._scene = _embree_scene(vertices, faces)
        v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
        n = np.cross(v1 - v0, v2 - v0)
        with np.errstate(divide="ignore", invalid="ignore"):
            n /= np.linalg.norm(n, axis=1, keepdims=True)
        self._planes = np.column_stack([n, np.einsum("ij,ij->i", n, v0)])  # n·x = offset (n, offset), NaN if degenerate
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        radius = float(np.linalg.norm(vertices - self.centre, axis=1).max())
        # Embree sees the vertices rounded to float32 (2⁻²⁴ relative): grow the bounds past that.
        margin = 1e-6 * (radius + float(np.abs(self.centre).max())) + 1e-9
        self.radius = radius + margin
        self.corners = np.array(
            [
                [x, y, z]
                for x in (lo[0] - margin, hi[0] + margin)
                for y in (lo[1] - margin, hi[1] + margin)
                for z in (lo[2] - margin, hi[2] + margin)
            ]
        )

    def first_triangles(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Index (M,) of the triangle each ray o + t·d (body frame; `origins` (M, 3) or one (3,)
        shared) meets first, −1 on a miss."""
        o = np.broadcast_to(np.asarray(origins, dtype=np.float32), directions.shape)  # embreex takes a broadcast array
        return self._scene.run(o, np.ascontiguousarray(directions, dtype=np.float32))

    def blocked(self, origins: np.ndarray, directions: np.ndarray, t_max: np.ndarray) -> np.ndarray:
        """Whether each ray o + t·d (body frame; `origins` (M, 3)) meets a triangle at some
        0 ≤ t ≤ t_max (M,) (embree's float32 occlusion query)."""
        o = np.ascontiguousarray(origins, dtype=np.float32)
        d = np.ascontiguousarray(directions, dtype=np.float32)
        return self._scene.run(o, d, dists=np.ascontiguousarray(t_max, dtype=np.float32), query="OCCLUDED") == 0

    def ray_parameters(
        self, triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(t, unit normal) where the rays o + t·d (float64, body frame; `origins` (M, 3) or one
        (3,)) meet the planes of their triangles; t is NaN for a degenerate triangle or a ray in
        its plane."""
        planes = self._planes[triangles]
        n = planes[:, :3]
        n_o = n @ origins if origins.ndim == 1 else np.einsum("ij,ij->i", n, origins)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (planes[:, 3] - n_o) / np.einsum("ij,ij->i", n, directions), n


@dataclass
class _Entry:
    mesh: weakref.ref
    content: int  # trimesh's hash of the mesh data when the surface was built
    surface: _Surface


class SurfaceCache:
    """Surfaces (BVH and planes) by `Body.key`. An entry lives as long as its mesh object (a weak
    reference drops it when the mesh is garbage collected, so meshes made anew every frame do not
    pile up) and is rebuilt if the mesh was edited in place. `builds` counts the surfaces built."""

    def __init__(self) -> None:
        self._entries: dict[Hashable, _Entry] = {}
        self.builds = 0

    def __len__(self) -> int:
        return len(self._entries)

    def surface(self, body: Body) -> _Surface:
        key, mesh = body.key, body.mesh
        entry = self._entries.get(key)
        if entry is None or entry.mesh() is not mesh or entry.content != hash(mesh):
            entry = _Entry(weakref.ref(mesh, lambda ref: self._drop(key, ref)), hash(mesh), _Surface(mesh))
            self._entries[key] = entry
            self.builds += 1
        return entry.surface

    def _drop(self, key: Hashable, ref: weakref.ref) -> None:
        entry = self._entries.get(key)
        if entry is not None and entry.mesh is ref:
            del self._entries[key]


SURFACES = SurfaceCache()


@dataclass
class _Placed:
    """A body's surface placed in the camera frame for one frame."""

    index: int  # position in PreparedScene.bodies
    surface: _Surface
    R_camera_body: np.ndarray
    p_camera_body: np.ndarray

    def to_body(self, points_camera: np.ndarray) -> np.ndarray:
        """Points (..., 3) from the camera frame to the body frame."""
        return (points_camera - self.p_camera_body) @ self.R_camera_body  # row-wise R_camera_body^T (p − p_camera_body)

    def to_camera(self, points_body: np.ndarray) -> np.ndarray:
        """Points (..., 3) from the body frame to the camera frame."""
        return points_body @ self.R_camera_body.T + self.p_camera_body


class _FirstHits:
    """The nearest hit so far of each of N rays: t (inf: none yet), body index (−1: none) and
    unit normal in the camera frame (NaN: none)."""

    def __init__(self, n: int):
        self.t = np.full(n, np.inf)
        self.body = np.full(n, -1, dtype=np.int64)
        self.normal_camera = np.full((n, 3), np.nan)

    def offer(self, rays: np.ndarray, t: np.ndarray, body: int, normal_camera: np.ndarray | None = None) -> None:
        """Hits of body `body` at ray parameters t (NaN: none) on the given rays; the nearer
        ones (t > 0) replace what the rays had."""
        nearer = (t > 0) & (t < self.t[rays])
        rays = rays[nearer]
        self.t[rays], self.body[rays] = t[nearer], body
        if normal_camera is not None:
            self.normal_camera[rays] = normal_camera[nearer]


def _axis_window(slopes: np.ndarray, f: float, c: float, margin_px: float, size: int) -> tuple[int, int]:
    """[start, stop) of the pixels along one image axis whose rays, moved by up to `margin_px`,
    pass between the extreme `slopes` (x/z or y/z)."""
    return max(math.ceil(f * slopes.min() + c - margin_px), 0), min(
        math.floor(f * slopes.max() + c + margin_px) + 1, size
    )


class PreparedScene:
    """Bodies placed in the camera frame with `T_camera_base` (each body's cached BVH at
    T_camera_body = T_camera_base · T_base_body): camera rays (`cast`), arbitrary rays
    (`first_hit`) and visibility between points (`visible_from`) against them. Building one
    costs only the BVHs of meshes not seen before."""

    def __init__(self, bodies: Sequence[Body], T_camera_base: np.ndarray):
        self.bodies = list(bodies)
        self.T_camera_base = rigid_transform(T_camera_base, "T_camera_base")
        self._placed: list[_Placed] = []
        for i, body in enumerate(self.bodies):
            if len(body.mesh.faces) == 0:
                continue
            T_camera_body = self.T_camera_base @ body.T_base_body
            self._placed.append(_Placed(i, SURFACES.surface(body), T_camera_body[:3, :3], T_camera_body[:3, 3]))

    def _pixel_windows(self, camera: CameraConfig, margin_px: float):
        """Each body with the pixel window (v0, v1, u0, u1), stop exclusive, outside which no
        ray (moved by up to `margin_px` pixels along each axis) meets its bounding box."""
        H, W = camera.height, camera.width
        for placed in self._placed:
            corners = placed.to_camera(placed.surface.corners)
            z = corners[:, 2]
            if (z <= 0).all():  # behind the camera: its rays reach only z > 0
                continue
            if (z <= 0).any():  # across the camera plane: the projection is unbounded
                (v0, v1), (u0, u1) = (0, H), (0, W)
            else:  # the box's projection is the hull of its projected corners
                u0, u1 = _axis_window(corners[:, 0] / z, camera.fx, camera.cx, margin_px, W)
                v0, v1 = _axis_window(corners[:, 1] / z, camera.fy, camera.cy, margin_px, H)
            if u0 < u1 and v0 < v1:
                yield placed, (v0, v1, u0, u1)

    def _rays_through_spheres(self, origins: np.ndarray, directions: np.ndarray):
        """Each body with the indices of the rays (unit directions; `origins` (N, 3), or one (3,)
        shared) that pass through its bounding sphere ahead of their origin."""
        if not self._placed or not len(directions):
            return
        centre = np.array([p.to_camera(p.surface.centre) for p in self._placed])  # (G, 3)
        r2 = np.array([p.surface.radius for p in self._placed])[:, None] ** 2
        # With w = c − o, the sphere's centre is at w·d along the ray and √(|w|² − (w·d)²) off it:
        # from outside the sphere the ray enters it iff w·d ≥ √(|w|² − r²), from inside always.
        if origins.ndim == 1:
            w = centre - origins
            w2 = (w * w).sum(axis=1)[:, None]
            entry = np.where(w2 <= r2, -np.inf, np.sqrt(np.maximum(w2 - r2, 0.0)))
        reach = []
        for start in range(0, len(directions), _CULL_CHUNK_RAYS):
            d = directions[start : start + _CULL_CHUNK_RAYS]
            if origins.ndim == 1:
                reach.append(w @ d.T >= entry)
                continue
            o = origins[start : start + _CULL_CHUNK_RAYS]
            along = centre @ d.T - np.einsum("ij,ij->i", o, d)[None, :]
            w2 = (centre * centre).sum(axis=1)[:, None] - 2.0 * (centre @ o.T) + (o * o).sum(axis=1)[None, :]
            with np.errstate(invalid="ignore"):
                reach.append((w2 <= r2) | (along >= np.sqrt(w2 - r2)))
        for placed, row in zip(self._placed, np.concatenate(reach, axis=1)):
            rays = np.flatnonzero(row)
            if len(rays):
                yield placed, rays

    def first_hit(self, origins_camera: np.ndarray, directions_camera: np.ndarray) -> np.ndarray:
        """Distance (N,) along each unit-normalised direction to the first surface hit, inf
        where the ray misses. Rays that share one origin are culled fastest."""
        o = np.asarray(origins_camera, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(directions_camera, dtype=np.float64).reshape(-1, 3)
        if o.shape != d.shape:
            raise ValueError(f"origins {o.shape} and directions {d.shape} must have the same shape")
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        if (norm == 0).any():
            raise ValueError("ray directions must not be zero")
        d = d / norm
        if len(o) and (o == o[0]).all():
            o = o[0]  # one origin (a projector, a camera): moved into each body frame once
        first = _FirstHits(len(d))
        for placed, rays in self._rays_through_spheres(o, d):
            o_body = placed.to_body(o if o.ndim == 1 else o[rays])
            d_body = d[rays] @ placed.R_camera_body
            triangle = placed.surface.first_triangles(o_body, d_body)
            hit = np.flatnonzero(triangle >= 0)
            t, _ = placed.surface.ray_parameters(triangle[hit], o_body if o.ndim == 1 else o_body[hit], d_body[hit])
            first.offer(rays[hit], t, placed.index)
        return first.t

    def visible_from(self, source_camera: np.ndarray, points_camera: np.ndarray, tolerance_m: float) -> np.ndarray:
        """Whether each point (N, 3) sees `source` (3,): no surface on the segment between them
        except within `tolerance_m` of the point. Decided by float32 occlusion rays from the
        points towards the source, so it is exact up to ~1e-7 relative."""
        source = np.asarray(source_camera, dtype=np.float64).reshape(3)
        points = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        d = points - source
        distance = np.linalg.norm(d, axis=1)
        if len(points) and distance.min() <= tolerance_m:
            raise ValueError(
                f"points must lie more than tolerance_m = {tolerance_m} from the source {source.tolist()}, "
                f"one is {distance.min()} from it"
            )
        d /= distance[:, None]
        start, reach = points - tolerance_m * d, distance - tolerance_m
        visible = np.ones(len(points), dtype=bool)
        for placed, rays in self._rays_through_spheres(source, d):  # a segment meets what its ray from the source meets
            blocked = placed.surface.blocked(placed.to_body(start[rays]), -d[rays] @ placed.R_camera_body, reach[rays])
            visible[rays[blocked]] = False
        return visible

    def cast(self, camera: CameraConfig, pixel_offsets: np.ndarray | None = None) -> DepthHits:
        """One ray per pixel through (u + du, v + dv) (eq. 1); `pixel_offsets` (H, W, 2) holds
        (du, dv), None casts through the pixel centres."""
        H, W = camera.height, camera.width
        du = dv = margin_px = 0.0
        if pixel_offsets is not None:
            offsets = np.asarray(pixel_offsets, dtype=np.float64)
            if offsets.shape != (H, W, 2) or not np.isfinite(offsets).all():
                raise ValueError(f"pixel_offsets must be finite with shape {(H, W, 2)}, got shape {offsets.shape}")
            du, dv, margin_px = offsets[..., 0], offsets[..., 1], max(-offsets.min(), offsets.max())
        d = np.empty((H, W, 3))
        d[..., 0] = ((np.arange(W) - camera.cx)[None, :] + du) / camera.fx
        d[..., 1] = ((np.arange(H) - camera.cy)[:, None] + dv) / camera.fy
        d[..., 2] = 1.0
        d32 = d.astype(np.float32)
        d = d.reshape(-1, 3)

        first = _FirstHits(H * W)
        for placed, (v0, v1, u0, u1) in self._pixel_windows(camera, margin_px):
            R = placed.R_camera_body
            o_body = placed.to_body(np.zeros(3))
            triangle = placed.surface.first_triangles(o_body, (d32[v0:v1, u0:u1] @ R.astype(np.float32)).reshape(-1, 3))
            hit = np.flatnonzero(triangle >= 0)
            rays = (v0 + hit // (u1 - u0)) * W + u0 + hit % (u1 - u0)
            t, n_body = placed.surface.ray_parameters(triangle[hit], o_body, d[rays] @ R)
            first.offer(rays, t, placed.index, n_body @ R.T)

        hit = np.flatnonzero(first.body >= 0)
        t, d_hit, n_hit = first.t[hit], d[hit], first.normal_camera[hit]
        cos = np.einsum("ij,ij->i", n_hit, d_hit) / np.linalg.norm(d_hit, axis=1)
        depth = np.full(H * W, np.nan)
        depth[hit] = t  # d_z = 1: the ray parameter is the depth
        point = np.full((H * W, 3), np.nan)
        point[hit] = t[:, None] * d_hit
        normal = first.normal_camera
        normal[hit[cos > 0]] *= -1.0  # face the camera
        incidence = np.full(H * W, np.nan)
        incidence[hit] = np.arccos(np.minimum(np.abs(cos), 1.0))
        return DepthHits(
            depth_m=depth.reshape(H, W),
            body=first.body.reshape(H, W),
            point_camera=point.reshape(H, W, 3),
            normal_camera=normal.reshape(H, W, 3),
            incidence_rad=incidence.reshape(H, W),
        )


def cast(
    bodies: Sequence[Body],
    camera: CameraConfig,
    T_camera_base: np.ndarray,
    pixel_offsets: np.ndarray | None = None,
) -> DepthHits:
    """Ray-cast the bodies through every pixel (builds a PreparedScene for one cast)."""
    return PreparedScene(bodies, T_camera_base).cast(camera, pixel_offsets)
