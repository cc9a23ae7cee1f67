"""The Python API: `Guard(config, robot, camera, T_camera_base).step(depth, joints, t)`.
A thin typed façade over the C++ pipeline; the frame runs in one call with the GIL released.
One Guard may be shared by threads: its calls are serialised (see `Guard`)."""

from __future__ import annotations

import threading

import numpy as np

from . import _core
from .config import CameraConfig, GuardConfig
from .result import ARMS, ArmResult, FrameResult
from .robot import Robot, load_robot


def core_intrinsics(camera: CameraConfig) -> _core.Intrinsics:
    """The C++ intrinsics struct of a CameraConfig (eq. 1)."""
    intrinsics = _core.Intrinsics()
    for name in ("width", "height", "fx", "fy", "cx", "cy", "depth_unit_m", "min_depth_m", "max_depth_m"):
        setattr(intrinsics, name, getattr(camera, name))
    return intrinsics


def core_config(config: GuardConfig) -> _core.PipelineConfig:
    """The C++ pipeline parameters of a GuardConfig (docs/design.md)."""
    c = _core.PipelineConfig()
    c.method = {"guard": _core.Method.GUARD, "proposed": _core.Method.PROPOSED, "previous": _core.Method.PREVIOUS}[
        config.method.name
    ]
    c.stages = _core.Stages.CORE if config.method.stages == "core" else _core.Stages.PCL_PRIMITIVES
    c.roi_radius_m = config.roi.radius_m
    c.superpixels = config.superpixels.count
    c.kmeans_max_iterations = config.superpixels.max_iterations
    c.kmeans_seed_iterations = config.superpixels.seed_iterations
    c.kmeans_tolerance_m = config.superpixels.tolerance_m
    c.robot_threshold_m = config.self_identification.robot_threshold_m
    c.sphere_filter = config.sphere_model.filter_factor
    c.sphere_min_points = config.sphere_model.min_points
    c.sphere_initial_radius_m = config.sphere_model.initial_radius_m
    c.sphere_radius_quantile = config.sphere_model.radius_quantile
    c.object_radius_m = config.obstacles.object_radius_m
    c.obstacle_radius_m = config.obstacles.obstacle_radius_m
    c.collision_filter = config.collision.filter_factor
    c.previous_radius_m = config.method.previous_radius_m
    c.surface_obstacles = config.obstacles.surface_obstacles
    c.refine_robot = config.self_identification.refine_robot
    c.release_outside_union = config.self_identification.release_outside_union
    c.release_unlearned = config.self_identification.release_unlearned
    c.occlusion_prior = config.sphere_model.occlusion_prior
    c.directional_radii = config.sphere_model.directional
    c.conservative_distance = config.collision.conservative
    c.contact_object = config.obstacles.object_contact
    c.object_beyond_tool = config.obstacles.object_beyond_tool
    c.envelope_quantile = config.self_identification.envelope_quantile
    c.seed_spheres = config.sphere_model.seed_first_update
    c.jump_reset_m = config.collision.jump_reset_m
    c.carve_free_space = config.collision.carve_free_space
    c.sphere_learned_updates = config.self_identification.learned_after_updates
    c.obstacle_min_points = config.obstacles.min_points
    c.object_contact_m = config.obstacles.object_contact_m
    c.noise_sigma_a_m = config.sensor_noise.sigma_a_m
    c.noise_sigma_b_per_m = config.sensor_noise.sigma_b_per_m
    c.margin_sigmas = config.sensor_noise.margin_sigmas
    c.margin_min_m = config.sensor_noise.margin_min_m
    return c


def _arm(core_arm) -> ArmResult:
    if not core_arm.valid:
        return ArmResult(obstacle_points=core_arm.obstacle_points)
    return ArmResult(
        distance=core_arm.distance,
        distance_raw=core_arm.distance_raw,
        p_robot_camera=core_arm.p_robot,
        p_obstacle_camera=core_arm.p_obstacle,
        p_robot_raw_camera=core_arm.p_robot_raw,
        p_obstacle_raw_camera=core_arm.p_obstacle_raw,
        sphere=core_arm.sphere if core_arm.sphere >= 0 else None,
        obstacle_points=core_arm.obstacle_points,
        closing_speed_mps=core_arm.closing_speed_mps,
    )


class Guard:
    """Self-identification and collision prediction for one depth camera watching the robot.

    Thread safety: `step` and `reset` may be called from several threads on one Guard. A lock
    serialises them: a second call waits until the running one has finished, because the pipeline
    reuses its per-frame buffers and carries its filter state from frame to frame. The k-means
    means, sphere radii and filters pass from call to call in the order the lock admits them, which
    `FrameResult.index` records. Frames run in parallel only on separate Guards, each with its own
    state."""

    def __init__(
        self,
        config: GuardConfig | None = None,
        robot: Robot | None = None,
        camera: CameraConfig | None = None,
        T_camera_base: np.ndarray | None = None,
    ):
        self.config = config or GuardConfig()
        self.robot = robot or load_robot(self.config.robot, self.config.skeleton.spacing_m)
        self.camera = camera or self.config.camera
        if T_camera_base is None:
            raise ValueError("T_camera_base is required: calibrate the camera (baxter-guard calibrate) and pass it")
        self.T_camera_base = np.array(T_camera_base, dtype=np.float64, order="C")  # a copy, any layout
        if self.T_camera_base.shape != (4, 4):
            raise ValueError(f"T_camera_base must be 4x4, got shape {self.T_camera_base.shape}")
        det = float(np.linalg.det(self.T_camera_base[:3, :3]))
        if det < 0:
            raise ValueError(
                f"T_camera_base: the rotation block is a reflection, det(R) = {det:.6g} (a rotation has det(R) = +1)"
            )
        self._pipeline = _core.Pipeline(
            self.robot.kinematics.core,
            self.robot.skeleton.core,
            core_config(self.config),
            core_intrinsics(self.camera),
            self.T_camera_base,
        )
        self._index = 0
        self._lock = threading.Lock()

    @property
    def joint_names(self) -> list[str]:
        """The order of the joint vector `step` takes."""
        return self.robot.joint_names

    def reset(self) -> None:
        """Forget the k-means means, sphere radii and collision filters (after a running `step`)."""
        with self._lock:
            self._pipeline.reset()

    def step(self, depth: np.ndarray, joints: np.ndarray, t: float) -> FrameResult:
        """One frame: depth (H, W) uint16 millimetres (0 = no reading), joints (n,) float64 in
        `joint_names` order, t seconds. Raises ValueError naming a bad input. Waits while another
        thread's `step` or `reset` on this Guard runs."""
        with self._lock:
            r = self._pipeline.process(depth, joints, float(t))
            index = self._index
            self._index += 1
        return FrameResult(
            index=index,
            t=float(t),
            labels=r.labels,
            superpixel_means_camera=r.superpixel_means,
            superpixel_labels=r.superpixel_labels,
            superpixel_sizes=r.superpixel_sizes,
            superpixel_obstacle_arms=r.superpixel_obstacle_arms,
            sphere_centres_camera=r.sphere_centres,
            sphere_radii=r.sphere_radii,
            sphere_counts=r.sphere_counts,
            arms={name: _arm(a) for name, a in zip(ARMS, r.arms)},
            valid_points=r.valid_points,
            roi_points=r.roi_points,
            robot_points=r.robot_points,
            timings_ms=dict(r.timings_ms),
        )
