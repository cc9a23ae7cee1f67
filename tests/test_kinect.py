"""The Kinect v1 sensor model (baxter_guard.sim.kinect) against its closed-form predictions:
noise statistics (Nguyen et al. 2012), the disparity lattice, projector shadows, grazing holes
and range limits."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from baxter_guard.camera import default_T_camera_base, invert_transform, look_at
from baxter_guard.config import CameraConfig
from baxter_guard.result import LABEL_OBJECT, LABEL_OTHER
from baxter_guard.sim import BaxterMeshes, Body, KinectModel, PreparedScene
from baxter_guard.sim.kinect import axial_sigma_m, lateral_sigma_px, quantise_depth
from baxter_guard.sim.poses import baxter_ready

KINECT = CameraConfig()
QUARTER = CameraConfig(width=160, height=120, fx=131.25, fy=131.25, cx=79.5, cy=59.5)
NARROW = CameraConfig(width=64, height=48, cx=31.5, cy=23.5)  # rays within 3.5° of the axis
FB = KINECT.fx * 0.075  # f·b, pixel·metres


def plane(point, normal, half_size: float = 30.0) -> Body:
    """A square of two triangles through `point` with `normal` (camera frame)."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    a = np.cross(n, [0.0, 1.0, 0.0]) if abs(n[1]) < 0.9 else np.cross(n, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    corners = [np.asarray(point) + half_size * (sa * a + sb * b) for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return Body("plane", LABEL_OTHER, trimesh.Trimesh(vertices=corners, faces=[[0, 1, 2], [0, 2, 3]], process=False))


def wall(z: float) -> Body:
    return plane([0.0, 0.0, z], [0.0, 0.0, -1.0])


def render(model: KinectModel, bodies, camera=KINECT, seed: int = 0):
    return model.render(PreparedScene(bodies, np.eye(4)), camera, np.random.default_rng(seed))


def predicted_sigma_m(z: float, incidence_rad: np.ndarray, quantised: bool) -> float:
    """σ of (reading − truth) on a plane at depth z: axial noise, plus uniform rounding errors of
    the disparity step (Δz = z²·step/(f·b)) and of the millimetre."""
    variance = axial_sigma_m(z, incidence_rad) ** 2 + 0.001**2 / 12
    if quantised:
        variance = variance + (z * z * (1 / 8) / FB) ** 2 / 12
    return float(np.sqrt(np.mean(variance)))


def test_noise_formulas():
    assert axial_sigma_m(1.0, 0.0) == pytest.approx(0.0012 + 0.0019 * 0.36)
    assert axial_sigma_m(2.0, np.pi / 4) == pytest.approx(0.0012 + 0.0019 * 1.6**2 + 0.0001 / np.sqrt(2.0))
    assert lateral_sigma_px(0.0) == pytest.approx(0.8)
    assert lateral_sigma_px(np.pi / 4) == pytest.approx(0.835)
    assert quantise_depth(3.01, KINECT.fx, 0.075, 1 / 8) == pytest.approx(FB / (np.round(FB / 3.01 * 8) / 8))


@pytest.mark.parametrize("quantise, tolerance", [(False, 0.03), (True, 0.25)])
def test_axial_noise_statistics_on_a_wall(quantise, tolerance):
    model = KinectModel(noise=True, quantise=quantise, shadows=False, holes=False)
    depth, truth = render(model, [wall(2.0)])
    assert (depth > 0).all()
    residual = depth / 1000.0 - truth.depth_m
    sigma = predicted_sigma_m(2.0, truth.incidence_rad, quantise)
    assert residual.std() == pytest.approx(sigma, rel=tolerance)
    assert abs(residual.mean()) < 5e-4


def test_truth_is_the_surface_each_reading_measured():
    """A 20×20×10 cm box 1 m in front of a wall at 2 m, lateral noise on: at the box's outline
    the jittered ray of some pixels reaches the wall. The hits returned (the truth) are those of
    the jittered rays, so every reading lies within the axial noise of its true point and its
    true body, and outline pixels whose reading is the wall are the wall's in the truth."""
    box = trimesh.creation.box(extents=[0.2, 0.2, 0.1]).apply_translation([0.0, 0.0, 1.0])
    model = KinectModel(noise=True, quantise=False, shadows=False, holes=False)
    depth, truth = render(model, [wall(2.0), Body("box", LABEL_OBJECT, box)])
    assert (depth > 0).all()
    residual_m = np.abs(depth / 1000.0 - truth.depth_m)
    assert residual_m.max() < 6 * predicted_sigma_m(2.0, np.array([0.0]), False) + 0.0005
    centres = PreparedScene([wall(2.0), Body("box", LABEL_OBJECT, box)], np.eye(4)).cast(KINECT)
    flipped = truth.body != centres.body  # outline pixels whose reading is the other body
    assert 50 < flipped.sum() < 0.2 * (centres.body == 1).sum()
    far_reading = depth[flipped & (centres.body == 1)] / 1000.0
    assert (far_reading > 1.9).all()  # the box at the pixel centre, the wall in the reading and the truth


def test_quantised_depths_lie_on_the_disparity_lattice():
    depth, _ = render(KinectModel(noise=True, quantise=True, shadows=False, holes=False), [wall(3.0)])
    values = np.unique(depth[depth > 0])
    k = np.round(FB / (values / 1000.0) * 8)  # disparity in eighths of a pixel
    np.testing.assert_array_equal(values, np.rint(1000.0 * FB / (k / 8)))
    assert len(values) >= 3  # σ_z(3 m) ≈ 14 mm spans several 29 mm lattice steps


def test_quantisation_without_noise_is_deterministic_rounding():
    depth, _ = render(KinectModel(noise=False, quantise=True, shadows=False, holes=False), [wall(3.01)])
    expected = np.rint(1000.0 * FB / (np.round(FB / 3.01 * 8) / 8))
    assert (depth == expected).all() and expected != 3010


def test_projector_shadow_left_of_an_object():
    """A 20×20×10 cm box 1 m away in front of a wall at 2 m. The projector at +x lights the wall
    past the box's left edge only where the projector's ray clears the box, so a band on the
    image's left of the box, f·b·(1/0.95 − 1/2) ≈ 21.8 px wide, has no reading; none on the right."""
    box = trimesh.creation.box(extents=[0.2, 0.2, 0.1]).apply_translation([0.0, 0.0, 1.0])
    depth, truth = render(
        KinectModel(noise=False, quantise=False, shadows=True, holes=False), [wall(2.0), Body("box", LABEL_OBJECT, box)]
    )
    row = 240
    a = (np.arange(KINECT.width) - KINECT.cx) / KINECT.fx  # x/z of each pixel's ray
    corners = np.array([[x, z] for x in (-0.1, 0.1) for z in (0.95, 1.05)])
    slope = (corners[:, 0] - 0.075) / corners[:, 1]  # x/z of the box's corners from the projector
    on_wall = truth.body[row] == 0
    wall_x = 2.0 * a  # the wall point each wall pixel sees
    shadowed = on_wall & ((wall_x - 0.075) / 2.0 > slope.min()) & ((wall_x - 0.075) / 2.0 < slope.max())
    np.testing.assert_array_equal(depth[row] == 0, shadowed)
    u = np.flatnonzero(shadowed)
    box_u = np.flatnonzero(truth.body[row] == 1)
    assert u.max() < box_u.min()  # the side away from the projector
    assert len(u) == pytest.approx(FB * (1 / 0.95 - 1 / 2.0), abs=1)
    assert (depth[truth.body == 1] > 0).all()


@pytest.mark.parametrize("tilt_deg, readings", [(85.0, False), (30.0, True)])
def test_grazing_incidence_gives_holes(tilt_deg, readings):
    alpha = np.deg2rad(tilt_deg)
    bodies = [plane([0.0, 0.0, 2.0], [np.sin(alpha), 0.0, -np.cos(alpha)])]
    model = KinectModel(noise=False, quantise=False, shadows=False, holes=True, max_range_m=8.0)
    depth, truth = render(model, bodies, NARROW)
    assert truth.hit.all()
    assert np.abs(truth.incidence_rad - alpha).max() < np.deg2rad(3.6)
    assert (depth > 0).all() if readings else (depth == 0).all()
    ideal, _ = render(
        KinectModel(noise=False, quantise=False, shadows=False, holes=False, max_range_m=8.0), bodies, NARROW
    )
    assert (ideal > 0).all()  # the holes come from the incidence, not the range


@pytest.mark.parametrize("z, readings", [(4.5, False), (0.45, False), (3.9, True), (0.55, True)])
def test_range_limits(z, readings):
    for model in (KinectModel.ideal(), KinectModel(shadows=False)):
        depth, _ = render(model, [wall(z)], NARROW)
        assert (depth > 0).all() if readings else (depth == 0).all(), (z, model)


def test_same_seed_same_image():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.2).apply_translation([0.1, 0.0, 1.5])
    bodies = [wall(2.5), Body("ball", LABEL_OBJECT, sphere)]
    a, _ = render(KinectModel(), bodies, QUARTER, seed=11)
    b, _ = render(KinectModel(), bodies, QUARTER, seed=11)
    c, _ = render(KinectModel(), bodies, QUARTER, seed=12)
    np.testing.assert_array_equal(a, b)
    assert (a != c).mean() > 0.3  # the 20 mm lattice at 2.5 m makes many pixels agree


def test_posed_bodies_seen_from_a_posed_camera_give_the_same_image():
    """The shadow test's scene with the box as a mesh in its own frame placed by T_base_body, and
    a camera away from the base: the images match those of the camera-frame meshes."""
    T_camera_base = look_at(eye_base=[1.2, -0.5, 0.8], target_base=[0.0, 0.1, 0.0])
    T_base_camera = invert_transform(T_camera_base)
    box = trimesh.creation.box(extents=[0.2, 0.2, 0.1])
    T_camera_box = trimesh.transformations.rotation_matrix(0.4, [0.3, 1.0, 0.2], point=[0.0, 0.0, 1.0])
    T_camera_box[:3, 3] += [0.0, 0.0, 1.0]
    posed = [
        Body("wall", LABEL_OTHER, wall(2.0).mesh, T_base_body=T_base_camera),
        Body("box", LABEL_OBJECT, box, T_base_body=T_base_camera @ T_camera_box),
    ]
    baked = [wall(2.0), Body("box", LABEL_OBJECT, box.copy().apply_transform(T_camera_box))]
    for model in (KinectModel.ideal(), KinectModel()):
        a, truth = model.render(PreparedScene(posed, T_camera_base), KINECT, np.random.default_rng(1))
        b, _ = model.render(PreparedScene(baked, np.eye(4)), KINECT, np.random.default_rng(1))
        assert (truth.body == 1).sum() > 5000
        if model.shadows:
            assert (a == 0).sum() > 1000  # the box's shadow on the wall
        assert (a != b).mean() < 1e-3, model


def test_invalid_parameters_are_named():
    with pytest.raises(ValueError, match="grazing_limit_deg"):
        KinectModel(grazing_limit_deg=95.0)
    with pytest.raises(ValueError, match="baseline_m"):
        KinectModel(baseline_m=0.0)
    with pytest.raises(ValueError, match="min_range_m < max_range_m"):
        KinectModel(min_range_m=3.0, max_range_m=2.0)


def test_noisy_baxter_frame(baxter):
    """The full model on the real Baxter at 1.5–2.7 m: most robot pixels read, and the typical
    error matches the model (median |e| of a normal is 0.674σ), edges and shadows aside."""
    scene = PreparedScene(BaxterMeshes(baxter).bodies(baxter_ready(baxter.joint_names)), default_T_camera_base())
    depth, truth = KinectModel().render(scene, KINECT, np.random.default_rng(5))
    robot = truth.hit
    read = robot & (depth > 0)
    assert read.sum() > 0.9 * robot.sum()
    # Nothing is behind the robot: readings off its true silhouette are lateral-noise bleed.
    assert (depth[~robot] > 0).sum() < 0.03 * robot.sum()
    z = float(np.median(truth.depth_m[robot]))
    error = np.abs(depth[read] / 1000.0 - truth.depth_m[read])
    assert np.median(error) == pytest.approx(
        0.674 * predicted_sigma_m(z, np.array([0.5]), True), rel=0.3
    )  # θ ≈ 30° typical
