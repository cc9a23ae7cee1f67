"""An independent closed-form point-to-triangle distance (Ericson, Real-Time Collision Detection,
§5.1.5: Voronoi regions of the triangle), vectorised over triangles; the oracle for the
simulator's ground-truth distances, which use coal."""

from __future__ import annotations

import numpy as np


def closest_points_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """For one point p (3,) and triangles (T, 3) x3, the closest point of each triangle to p."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v_in, w_in = vb / denom, vc / denom
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out = a + v_in[:, None] * ab + w_in[:, None] * ac  # interior (degenerate regions are overridden below)
    regions = [  # later regions override earlier ones, so list them from the least to the most specific
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + t_bc[:, None] * (c - b)),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + t_ac[:, None] * ac),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + t_ab[:, None] * ab),
        ((d6 >= 0) & (d5 <= d6), c),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d1 <= 0) & (d2 <= 0), a),
    ]
    for mask, point in regions:
        out[mask] = point[mask]
    return out


def point_mesh_distance(p: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> tuple[float, np.ndarray]:
    """Distance from p to a triangle mesh and the closest point on it, by brute force."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    q = closest_points_on_triangles(np.asarray(p, float), a, b, c)
    d = np.linalg.norm(q - p, axis=1)
    i = int(np.nanargmin(d))
    return float(d[i]), q[i]


def points_mesh_distance(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> tuple[float, int, np.ndarray]:
    """(distance, index of the point, closest mesh point): the least distance of any of the points
    to the triangle mesh, exactly. A triangle with centroid c and farthest vertex rho from it is no
    nearer to p than |p − c| − rho, so only the (point, triangle) pairs with that bound within the
    best distance found so far are measured by closest_points_on_triangles; points are taken in the
    order of their nearest centroid and stop once even the largest rho cannot beat the best."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    centre = (a + b + c) / 3.0
    rho = np.sqrt(np.max([np.einsum("ij,ij->i", v - centre, v - centre) for v in (a, b, c)], axis=0))
    rho_max = float(rho.max())
    tree = cKDTree(centre)
    nearest_centre, _ = tree.query(points)
    best, best_index, best_point = np.inf, -1, np.full(3, np.nan)
    for i in np.argsort(nearest_centre):
        if nearest_centre[i] - rho_max > best:
            break
        reach = (best if np.isfinite(best) else nearest_centre[i] + 2.0 * rho_max) + rho_max
        candidates = np.asarray(tree.query_ball_point(points[i], reach), dtype=np.int64)
        candidates = candidates[np.linalg.norm(centre[candidates] - points[i], axis=1) - rho[candidates] <= best]
        if len(candidates) == 0:
            continue
        q = closest_points_on_triangles(points[i], a[candidates], b[candidates], c[candidates])
        d = np.linalg.norm(q - points[i], axis=1)
        k = int(np.nanargmin(d))
        if d[k] < best:
            best, best_index, best_point = float(d[k]), int(i), q[k]
    return best, best_index, best_point
