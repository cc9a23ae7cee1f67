"""A Kinect v1 depth sensor: ideal ray-cast depth turned into what the sensor reports.

Steps, each switchable (`KinectModel` fields):
- lateral noise: every pixel's ray is jittered by a Gaussian sub-pixel offset of
  σ_L(θ) = 0.8 + 0.035·θ/(π/2 − θ) pixels (Nguyen, Izadi & Lovell 2012, "Modeling Kinect Sensor
  Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT), θ the incidence angle of the
  noise-free hit; at depth edges this mixes the two surfaces like the real sensor does;
- axial noise: z += N(0, σ_z²) with σ_z(z, θ) = 0.0012 + 0.0019·(z − 0.4)² + (0.0001/√z)·θ²/(π/2 − θ)²
  metres (same paper);
- disparity quantisation: the sensor measures disparity d = f·b/z pixels in steps of 1/8 pixel,
  so z = f·b/d_q with d_q = round(d·8)/8 (f = fx, b the projector–camera baseline);
- projector shadows: the IR projector sits at (+b, 0, 0) in the camera frame; a surface point
  that the projector cannot light (its ray to the point hits something more than
  `shadow_tolerance_m` earlier) gets no reading;
- holes at grazing incidence: no reading where θ > `grazing_limit_deg`;
and always: no reading outside [min_range_m, max_range_m]. Depth images are uint16 in the
camera's depth unit (millimetres), 0 = no reading (OpenNI).

The grazing limit defaults to 80°: there the angular term of σ_z has grown to the size of the
distance term at 2 m (≈4.5 mm vs 6 mm) and keeps diverging, the projected speckle is stretched
about 6× along the slope so block matching fails, and Nguyen et al. fit their model only up to
about 70–80°.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import CameraConfig
from .raycast import DepthHits, PreparedScene


def lateral_sigma_px(incidence_rad: np.ndarray) -> np.ndarray:
    """σ_L(θ) in pixels (Nguyen et al. 2012)."""
    theta = np.asarray(incidence_rad, dtype=np.float64)
    return 0.8 + 0.035 * theta / (np.pi / 2 - theta)


def axial_sigma_m(z_m: np.ndarray, incidence_rad: np.ndarray) -> np.ndarray:
    """σ_z(z, θ) in metres (Nguyen et al. 2012)."""
    z = np.asarray(z_m, dtype=np.float64)
    theta = np.asarray(incidence_rad, dtype=np.float64)
    return 0.0012 + 0.0019 * (z - 0.4) ** 2 + (0.0001 / np.sqrt(z)) * theta**2 / (np.pi / 2 - theta) ** 2


def quantise_depth(z_m: np.ndarray, focal_px: float, baseline_m: float, step_px: float) -> np.ndarray:
    """Depth after rounding the disparity f·b/z to multiples of `step_px`; inf where the
    rounded disparity is 0 (beyond any range)."""
    fb = focal_px * baseline_m
    with np.errstate(divide="ignore"):
        disparity = np.round(fb / np.asarray(z_m, dtype=np.float64) / step_px) * step_px
        return fb / disparity


@dataclass
class KinectModel:
    noise: bool = True  # axial + lateral noise
    quantise: bool = True  # disparity quantisation
    shadows: bool = True  # projector shadowing at depth discontinuities
    holes: bool = True  # no reading at grazing incidence
    baseline_m: float = 0.075  # IR projector to IR camera, along +x of the camera frame
    disparity_step_px: float = 1.0 / 8.0
    min_range_m: float = 0.5
    max_range_m: float = 4.0
    grazing_limit_deg: float = 80.0
    shadow_tolerance_m: float = 0.005  # an occluder nearer than this to the lit point does not count

    def __post_init__(self) -> None:
        for name in ("baseline_m", "disparity_step_px", "shadow_tolerance_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"KinectModel.{name} must be positive, got {getattr(self, name)!r}")
        if not 0 <= self.min_range_m < self.max_range_m:
            raise ValueError(
                "KinectModel range must satisfy 0 <= min_range_m < max_range_m, "
                f"got [{self.min_range_m}, {self.max_range_m}]"
            )
        if not 0 < self.grazing_limit_deg < 90:
            raise ValueError(f"KinectModel.grazing_limit_deg must lie in (0, 90), got {self.grazing_limit_deg!r}")

    @classmethod
    def ideal(cls) -> KinectModel:
        """Exact depth (rounded to the depth unit), only range-limited."""
        return cls(noise=False, quantise=False, shadows=False, holes=False)

    def render(
        self, scene: PreparedScene, camera: CameraConfig, rng: np.random.Generator
    ) -> tuple[np.ndarray, DepthHits]:
        """(depth image (H, W) uint16, the noise-free hit of the ray each pixel's reading came
        from). With lateral noise that ray is the pixel centre's jittered by σ_L; the hit is
        where it meets the surface, before the axial noise and the quantisation. Ground truth is
        taken from these hits, so a pixel's true label and point are those of the surface its
        reading measured: at a silhouette whose jittered ray reached the body behind, the truth
        is that body, not the one through the pixel centre."""
        centres = scene.cast(camera)
        limit = np.deg2rad(self.grazing_limit_deg)
        measured = centres
        if self.noise:
            # The angular terms diverge at 90°: beyond the grazing limit they are held at it.
            theta = np.minimum(np.nan_to_num(centres.incidence_rad, nan=0.0), limit)
            offsets = rng.standard_normal((camera.height, camera.width, 2)) * lateral_sigma_px(theta)[..., None]
            measured = scene.cast(camera, offsets)

        hit = measured.hit
        z = np.where(hit, measured.depth_m, np.inf)
        theta = np.where(hit, measured.incidence_rad, 0.0)
        if self.noise:
            z = z + rng.standard_normal(z.shape) * np.where(
                hit, axial_sigma_m(np.where(hit, z, 1.0), np.minimum(theta, limit)), 0.0
            )
        if self.quantise:
            z = np.where(
                hit, quantise_depth(np.where(hit, z, 1.0), camera.fx, self.baseline_m, self.disparity_step_px), np.inf
            )

        valid = hit & (z >= self.min_range_m) & (z <= self.max_range_m)
        if self.holes:
            valid &= theta <= limit
        if self.shadows:
            valid[valid] = self._lit(scene, measured.point_camera[valid])

        units = np.rint(np.where(valid, z, 0.0) / camera.depth_unit_m)
        depth = np.where(valid & (units <= np.iinfo(np.uint16).max), units, 0).astype(np.uint16)
        return depth, measured

    def _lit(self, scene: PreparedScene, points_camera: np.ndarray) -> np.ndarray:
        """Whether the projector at (+b, 0, 0) reaches each point before anything else."""
        return scene.visible_from(np.array([self.baseline_m, 0.0, 0.0]), points_camera, self.shadow_tolerance_m)
