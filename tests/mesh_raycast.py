"""An independent first-hit ray caster for triangle-mesh bodies, the oracle for the simulator's
ray hits and truth labels (which use embree): every pixel centre's ray of the pinhole of eq. 1
against every triangle whose projected bounding box contains that pixel centre, by
Möller–Trumbore in float64; the nearest positive hit wins (ties: the body listed first)."""

from __future__ import annotations

import numpy as np

from baxter_guard.config import CameraConfig

_CHUNK = 1 << 20  # (triangle, pixel) pairs per block


def _candidate_pairs(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, camera: CameraConfig
) -> tuple[np.ndarray, np.ndarray]:
    """(triangle, pixel) pairs where the pixel centre lies in the triangle's projected bounding
    box; a triangle reaching behind z = 0.01 m is paired with every pixel."""
    H, W = camera.height, camera.width
    z = np.stack([a[:, 2], b[:, 2], c[:, 2]], axis=1)
    front = np.flatnonzero(z.min(axis=1) > 0.01)
    P = np.stack([a[front], b[front], c[front]], axis=1)
    u = camera.fx * P[..., 0] / P[..., 2] + camera.cx
    v = camera.fy * P[..., 1] / P[..., 2] + camera.cy
    u0 = np.maximum(np.ceil(u.min(axis=1) - 1e-9), 0).astype(np.int64)
    u1 = np.minimum(np.floor(u.max(axis=1) + 1e-9), W - 1).astype(np.int64)
    v0 = np.maximum(np.ceil(v.min(axis=1) - 1e-9), 0).astype(np.int64)
    v1 = np.minimum(np.floor(v.max(axis=1) + 1e-9), H - 1).astype(np.int64)
    nu, nv = np.maximum(u1 - u0 + 1, 0), np.maximum(v1 - v0 + 1, 0)
    n = nu * nv
    keep = n > 0
    front, u0, v0, nu, n = front[keep], u0[keep], v0[keep], nu[keep], n[keep]
    k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)  # index within each triangle's box
    cols = np.repeat(nu, n)
    triangles = [np.repeat(front, n)]
    pixels = [(np.repeat(v0, n) + k // cols) * W + np.repeat(u0, n) + k % cols]
    behind = np.flatnonzero((z.min(axis=1) <= 0.01) & (z.max(axis=1) > 0.0))
    if len(behind):
        triangles.append(np.repeat(behind, H * W))
        pixels.append(np.tile(np.arange(H * W), len(behind)))
    return np.concatenate(triangles), np.concatenate(pixels)


def pixel_rays(camera: CameraConfig) -> np.ndarray:
    """(H·W, 3) directions d = ((u − cx)/fx, (v − cy)/fy, 1), raster order (d_z = 1: t is the depth)."""
    v, u = np.divmod(np.arange(camera.height * camera.width), camera.width)
    return np.column_stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones(len(u))])


def first_hits(bodies, T_camera_base: np.ndarray, camera: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    """(index into `bodies` of each pixel's first hit, −1 on a miss (H, W); the hit points in the
    camera frame (H, W, 3), NaN on a miss) for bodies with a base-frame mesh `mesh_base`."""
    rays = pixel_rays(camera)
    best_t = np.full(len(rays), np.inf)
    best_body = np.full(len(rays), -1, dtype=np.int64)
    R, t = T_camera_base[:3, :3], T_camera_base[:3, 3]
    for index, body in enumerate(bodies):
        V = np.asarray(body.mesh_base.vertices) @ R.T + t
        F = np.asarray(body.mesh_base.faces)
        a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
        triangles, pixels = _candidate_pairs(a, b, c, camera)
        for start in range(0, len(triangles), _CHUNK):
            tri, px = triangles[start : start + _CHUNK], pixels[start : start + _CHUNK]
            d, origin_to_a = rays[px], a[tri]
            e1, e2 = b[tri] - origin_to_a, c[tri] - origin_to_a
            p = np.cross(d, e2)
            det = np.einsum("ij,ij->i", e1, p)
            ok = np.abs(det) > 1e-18  # a ray in the triangle's plane (or a degenerate triangle) misses
            inv = 1.0 / np.where(ok, det, 1.0)
            s = -origin_to_a  # ray origin (the camera centre) minus a
            bu = np.einsum("ij,ij->i", s, p) * inv
            q = np.cross(s, e1)
            bv = np.einsum("ij,ij->i", d, q) * inv
            depth = np.einsum("ij,ij->i", e2, q) * inv
            hit = ok & (bu >= 0.0) & (bv >= 0.0) & (bu + bv <= 1.0) & (depth > 0.0)
            px, depth = px[hit], depth[hit]
            nearer = np.full(len(px), False)
            order = np.lexsort((depth, px))
            first = order[np.r_[True, px[order][1:] != px[order][:-1]]] if len(px) else order
            nearer[first] = depth[first] < best_t[px[first]]  # strict: a tie keeps the earlier body
            best_t[px[nearer]] = depth[nearer]
            best_body[px[nearer]] = index
    hit = np.isfinite(best_t)
    points = np.where(hit[:, None], best_t[:, None] * rays, np.nan)
    return best_body.reshape(camera.height, camera.width), points.reshape(camera.height, camera.width, 3)
