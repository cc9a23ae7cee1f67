"""Conversions between ROS 1 messages and the guard's arrays (docs/formats.md conventions): depth
sensor_msgs/Image in; sphere model, collision pairs and obstacle points out, in the base frame."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, PointStamped
from sensor_msgs.msg import Image, PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..camera import transform_points
from ..config import CameraConfig
from ..result import LABEL_OBSTACLE, FrameResult

DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
MAX_DEPTH_MM = np.iinfo(np.uint16).max


class DepthImageError(ValueError):
    """A depth image message that cannot be used; the message names the offending value."""


def depth_from_image(msg: Image, width: int, height: int) -> np.ndarray:
    """(height, width) uint16 millimetres (0 = no reading) from a 16UC1/mono16 (millimetres) or
    32FC1 (metres; NaN, inf and <= 0 become 0) image. Raises DepthImageError on another encoding,
    another size, or a data buffer that does not match step × height."""
    if msg.encoding not in DEPTH_ENCODINGS:
        raise DepthImageError(f"depth image encoding {msg.encoding!r} is not one of {list(DEPTH_ENCODINGS)}")
    if (msg.width, msg.height) != (width, height):
        raise DepthImageError(f"depth image is {msg.width}x{msg.height}, expected {width}x{height}")
    float_image = msg.encoding == "32FC1"
    item = 4 if float_image else 2
    if msg.step < width * item:
        raise DepthImageError(f"depth image step {msg.step} is below width × {item} = {width * item} bytes")
    if len(msg.data) != msg.step * height:
        raise DepthImageError(
            f"depth image has {len(msg.data)} data bytes, expected step × height = {msg.step * height}"
        )
    dtype = np.dtype(("f4" if float_image else "u2")).newbyteorder(">" if msg.is_bigendian else "<")
    rows = np.frombuffer(msg.data, dtype=np.uint8).reshape(height, msg.step)[:, : width * item]
    values = rows.copy().view(dtype).reshape(height, width)
    if not float_image:
        return values.astype(np.uint16)
    mm = np.where(np.isfinite(values) & (values > 0), np.rint(values.astype(np.float64) * 1000.0), 0.0)
    return np.where(mm <= MAX_DEPTH_MM, mm, 0).astype(np.uint16)


def obstacle_points_camera(result: FrameResult, depth: np.ndarray, camera: CameraConfig) -> np.ndarray:
    """(N, 3) camera-frame points of the pixels labelled obstacle (eq. 1)."""
    v, u = np.nonzero(result.labels == LABEL_OBSTACLE)
    z = depth[v, u].astype(np.float64) * camera.depth_unit_m
    return np.column_stack([(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z])


def point_cloud(header: Header, points: np.ndarray) -> PointCloud2:
    """A dense x, y, z float32 PointCloud2 of (N, 3) points."""
    xyz = np.ascontiguousarray(points, dtype="<f4").reshape(-1, 3)
    fields = [PointField(name, 4 * i, PointField.FLOAT32, 1) for i, name in enumerate("xyz")]
    return PointCloud2(
        header=header,
        height=1,
        width=len(xyz),
        fields=fields,
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(xyz),
        data=xyz.tobytes(),
        is_dense=True,
    )


def point_stamped(header: Header, p: np.ndarray) -> PointStamped:
    return PointStamped(header=header, point=Point(*map(float, p)))


def sphere_markers(header: Header, centres: np.ndarray, radii: np.ndarray, namespace: str = "spheres") -> list[Marker]:
    """One SPHERE marker per sphere of the model (id = sphere index); spheres of radius 0 (never
    updated) are sent as DELETE so that RViz drops them."""
    markers = []
    for k, (c, r) in enumerate(zip(centres, radii)):
        m = Marker(header=header, ns=namespace, id=k, type=Marker.SPHERE)
        m.action = Marker.ADD if r > 0 else Marker.DELETE
        m.pose.position = Point(*map(float, c))
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = 2.0 * float(r)
        m.color = ColorRGBA(0.2, 0.6, 1.0, 0.4)
        markers.append(m)
    return markers


def collision_marker(header: Header, arm: str, p_robot: np.ndarray | None, p_obstacle: np.ndarray | None) -> Marker:
    """A LINE_LIST from the robot point to the obstacle point of one arm; DELETE without a pair."""
    m = Marker(header=header, ns=f"collision/{arm}", id=0, type=Marker.LINE_LIST)
    m.pose.orientation.w = 1.0
    if p_robot is None or p_obstacle is None:
        m.action = Marker.DELETE
        return m
    m.action = Marker.ADD
    m.points = [Point(*map(float, p_robot)), Point(*map(float, p_obstacle))]
    m.scale.x = 0.01
    m.color = ColorRGBA(1.0, 0.2, 0.1, 1.0)
    return m


def model_markers(header: Header, result: FrameResult, T_base_camera: np.ndarray) -> MarkerArray:
    """The sphere model and every arm's collision pair of one frame, in `header`'s frame (base)."""
    markers = sphere_markers(header, transform_points(T_base_camera, result.sphere_centres_camera), result.sphere_radii)
    for arm, a in result.arms.items():
        pair = [
            None if p is None else transform_points(T_base_camera, p) for p in (a.p_robot_camera, a.p_obstacle_camera)
        ]
        markers.append(collision_marker(header, arm, *pair))
    return MarkerArray(markers=markers)
