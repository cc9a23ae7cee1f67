"""What one frame of the guard produces (docs/formats.md), shared by the C++ core's façade and the
numpy reference implementation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core

# Per-pixel and per-superpixel label codes (docs/formats.md), as the C++ core defines them.
LABEL_NONE, LABEL_ROBOT, LABEL_OBSTACLE, LABEL_OBJECT, LABEL_OTHER = (
    _core.LABEL_NONE,
    _core.LABEL_ROBOT,
    _core.LABEL_OBSTACLE,
    _core.LABEL_OBJECT,
    _core.LABEL_OTHER,
)
SUPERPIXEL_EMPTY = _core.SUPERPIXEL_EMPTY
ARMS = ("left", "right")


@dataclass
class ArmResult:
    """The collision pair of one arm (§3.5). Points are in the camera frame; None when no
    obstacle of this arm was found this frame."""

    distance: float | None = None  # filtered (eq. 13): from p_obstacle to the sphere model's surface
    distance_raw: float | None = None
    p_robot_camera: np.ndarray | None = None  # on the sphere surface, towards p_obstacle
    p_obstacle_camera: np.ndarray | None = None  # filtered obstacle point p*_co (eq. 13)
    p_robot_raw_camera: np.ndarray | None = None
    p_obstacle_raw_camera: np.ndarray | None = None
    sphere: int | None = None  # index of the sphere (x_k) of the filtered pair
    segment: int | None = None  # the arm's movable skeleton segment nearest p_robot (the link the pair acts on)
    obstacle_points: int = 0
    closing_speed_mps: float | None = None  # how fast `distance` shrinks, m/s (filtered; > 0 approaching)


@dataclass
class FrameResult:
    """One frame's output, every point in the camera frame (`camera.invert_transform(T_camera_base)`
    maps them to the base frame, as `io.results.result_line` does for results.jsonl)."""

    index: int
    t: float
    labels: np.ndarray  # (H, W) uint8, LABEL_* codes
    superpixel_means_camera: np.ndarray  # (k_s, 3)
    superpixel_labels: np.ndarray  # (k_s,) int8: LABEL_* or SUPERPIXEL_EMPTY
    superpixel_sizes: np.ndarray  # (k_s,) int64
    superpixel_obstacle_arms: np.ndarray  # (k_s,) uint8 bit 0 left, bit 1 right
    sphere_centres_camera: np.ndarray  # (K, 3): the x_k
    sphere_radii: np.ndarray  # (K,) filtered radii r*_k (eq. 10)
    sphere_counts: np.ndarray  # (K,) int64: robot points assigned to each sphere this frame
    arms: dict[str, ArmResult]
    valid_points: int
    roi_points: int
    robot_points: int
    timings_ms: dict[str, float] = field(default_factory=dict)
