"""Camera geometry: the pinhole model of eq. 1 and eye-to-hand camera poses."""

from __future__ import annotations

import numpy as np

from .config import CameraConfig


def look_at(
    eye_base: np.ndarray, target_base: np.ndarray, up_base: np.ndarray = np.array([0.0, 0.0, 1.0])
) -> np.ndarray:
    """T_camera_base of an optical-frame camera (x right, y down, z forward) at `eye_base`
    looking at `target_base`, with image-up towards `up_base`."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye_base, target_base, up_base))
    z = target - eye
    if np.linalg.norm(z) < 1e-9:
        raise ValueError("look_at: eye and target coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: viewing direction is parallel to up")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T_base_camera = np.eye(4)
    T_base_camera[:3, :3] = np.column_stack([x, y, z])
    T_base_camera[:3, 3] = eye
    return invert_transform(T_base_camera)


def invert_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform."""
    inv = np.eye(4)
    inv[:3, :3] = T[:3, :3].T
    inv[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return inv


def transform_points(T_b_a: np.ndarray, points_a: np.ndarray) -> np.ndarray:
    """Points (N, 3) or one point (3,) in frame a, expressed in frame b: R p + t, row-wise."""
    return np.asarray(points_a, dtype=np.float64) @ T_b_a[:3, :3].T + T_b_a[:3, 3]


def default_T_camera_base() -> np.ndarray:
    """The simulator's eye-to-hand Kinect: 2.3 m in front of Baxter's torso, 1.5 m high over the
    pedestal's floor (base z = 0 is the torso joint, ~0.93 m above the floor), looking at the
    torso. Far enough that both arms and a hand reaching for them stay in the 62° field of view."""
    return look_at(eye_base=np.array([2.5, 0.0, 0.55]), target_base=np.array([0.25, 0.0, 0.15]))


def project(points_camera: np.ndarray, camera: CameraConfig) -> np.ndarray:
    """Pixel coordinates (N, 2) of camera-frame points: the inverse of eq. 1."""
    p = np.asarray(points_camera, dtype=np.float64)
    z = p[:, 2]
    return np.column_stack([camera.fx * p[:, 0] / z + camera.cx, camera.fy * p[:, 1] / z + camera.cy])
