"""The analytic renderer (baxter_guard.testing.analytic) against closed-form truth (eq. 1 pinhole)."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.camera import look_at
from baxter_guard.config import CameraConfig
from baxter_guard.testing import analytic as an

KINECT = CameraConfig()  # 640x480, f = 525, c = (319.5, 239.5)
# A camera whose principal point is a pixel centre, so pixel (320, 240) looks straight down z.
CENTRED = CameraConfig(cx=320.0, cy=240.0)


def ray(camera: CameraConfig, u: float, v: float) -> np.ndarray:
    """Eq. 1: the direction of pixel (u, v), scaled so that its z is 1."""
    return np.array([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0])


def sphere_z(camera: CameraConfig, u: float, v: float, c: np.ndarray, r: float) -> float:
    """Oracle: geometric ray–sphere solution with a unit direction, returned as z (nan if missed)."""
    d = ray(camera, u, v)
    n = d / np.linalg.norm(d)
    tc = n @ c
    h2 = r * r - (c @ c - tc * tc)
    if h2 < 0:
        return np.nan
    return (tc - np.sqrt(h2)) * n[2]


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    p = np.atleast_2d(p)
    ab = b - a
    s = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def pixel_point(rendered: an.RenderedScene, camera: CameraConfig, u: int, v: int) -> np.ndarray:
    return ray(camera, u, v) * rendered.z_m[v, u]


# ---------------------------------------------------------------------------------------------
# Planes


def test_fronto_parallel_plane_is_1500_mm_everywhere():
    out = an.render(an.AnalyticScene(background=an.Plane([0, 0, 1.5], [0, 0, -1])), KINECT)
    assert out.depth.shape == (480, 640) and out.depth.dtype == np.uint16
    assert (out.depth == 1500).all()
    np.testing.assert_allclose(out.z_m, 1.5, atol=1e-12)
    assert (out.kind == an.KIND_BACKGROUND).all() and (out.primitive == 0).all()


def test_tilted_plane_depth_equals_analytic_z():
    # z = 2 + 0.3 x − 0.2 y; with x = dx z, y = dy z (eq. 1): z = 2 / (1 − 0.3 dx + 0.2 dy).
    plane = an.Plane(point=[0, 0, 2.0], normal=[-0.3, 0.2, 1.0])
    out = an.render(an.AnalyticScene(background=plane), KINECT)
    for u, v in [(0, 0), (639, 0), (0, 479), (639, 479), (320, 240), (100, 400), (555, 77)]:
        d = ray(KINECT, u, v)
        z = 2.0 / (1.0 - 0.3 * d[0] + 0.2 * d[1])
        assert out.z_m[v, u] == pytest.approx(z, abs=1e-12)
        assert out.depth[v, u] == round(z * 1000)


def test_out_of_range_and_behind_camera_give_no_reading():
    far = an.render(an.AnalyticScene(background=an.Plane([0, 0, 4.5], [0, 0, 1])), KINECT)
    assert (far.depth == 0).all()  # beyond max_depth_m: a hit, but no reading
    assert (far.kind == an.KIND_BACKGROUND).all() and np.isfinite(far.z_m).all()
    assert len(an.visible_points(far, KINECT, an.KIND_BACKGROUND)) == 0
    assert len(an.visible_points(far, KINECT, an.KIND_BACKGROUND, valid_only=False)) == 640 * 480
    behind = an.render(
        an.AnalyticScene(obstacles=[an.Sphere([0, 0, -2.0], 0.5)], background=an.Plane([0, 0, -1.0], [0, 0, 1])), KINECT
    )
    assert (behind.depth == 0).all() and (behind.kind == an.KIND_NONE).all()
    assert np.isnan(behind.z_m).all() and (behind.primitive == -1).all()
    # A sphere nearer than min_depth_m occludes the wall but reads 0.
    near = an.render(
        an.AnalyticScene(obstacles=[an.Sphere([0, 0, 0.3], 0.05)], background=an.Plane([0, 0, 2.0], [0, 0, 1])), KINECT
    )
    assert near.kind[240, 320] == an.KIND_OBSTACLE and near.depth[240, 320] == 0
    assert near.depth[0, 0] == 2000


# ---------------------------------------------------------------------------------------------
# Spheres


def test_sphere_on_axis():
    c, r = np.array([0.0, 0.0, 2.0]), 0.2
    out = an.render(an.AnalyticScene(obstacles=[an.Sphere(c, r)]), KINECT)
    # The four pixels around the principal point (319.5, 239.5) are within 0.02 mm of z = 1.8.
    assert (out.depth[239:241, 319:321] == 1800).all()
    np.testing.assert_allclose(out.z_m[239:241, 319:321], 1.8, atol=2e-5)
    # Silhouette: a circle of radius f·r / sqrt(d² − r²) pixels around the principal point.
    rho = KINECT.fx * r / np.sqrt(c[2] ** 2 - r * r)
    hit = out.kind == an.KIND_OBSTACLE
    v, u = np.mgrid[0:480, 0:640]
    radial = np.hypot(u - KINECT.cx, v - KINECT.cy)
    assert np.sqrt(hit.sum() / np.pi) == pytest.approx(rho, abs=1.0)
    assert radial[hit].max() == pytest.approx(rho, abs=1.0)
    clear = np.abs(radial - rho) > 1e-6
    assert np.array_equal(hit[clear], (radial < rho)[clear])  # exact up to the boundary itself
    # z_m equals the analytic ray–sphere solution.
    rng = np.random.default_rng(1)
    for uu, vv in zip(rng.integers(260, 380, 50), rng.integers(180, 300, 50)):
        expected = sphere_z(KINECT, uu, vv, c, r)
        if np.isnan(expected):
            assert np.isnan(out.z_m[vv, uu]) and out.kind[vv, uu] == an.KIND_NONE
        else:
            assert out.z_m[vv, uu] == pytest.approx(expected, abs=1e-9)
            assert out.depth[vv, uu] == round(expected * 1000)


def test_off_axis_sphere_and_nearest_wins():
    big, small = an.Sphere([0.3, -0.2, 2.5], 0.3), an.Sphere([0.25, -0.15, 1.6], 0.05)
    out = an.render(an.AnalyticScene(obstacles=[big, small], background=an.Plane([0, 0, 3], [0, 0, 1])), KINECT)
    for i, s in enumerate((big, small)):
        pts = an.visible_points(out, KINECT, an.KIND_OBSTACLE, primitive=i)
        assert len(pts) > 50
        np.testing.assert_allclose(np.linalg.norm(pts - s.centre, axis=1), s.radius, atol=1e-9)
    # The small sphere is in front of the big one: it is drawn whole, the big one around it.
    u, v = np.round(KINECT.fx * small.centre[:2] / small.centre[2] + [KINECT.cx, KINECT.cy]).astype(int)
    assert out.primitive[v, u] == 1
    assert out.z_m[v, u] == pytest.approx(sphere_z(KINECT, u, v, small.centre, small.radius), abs=1e-9)


# ---------------------------------------------------------------------------------------------
# Capsules


def capsule_x(r: float = 0.1) -> an.Capsule:
    """Along camera x at y = 0, z = 2, from x = −0.3 to 0.3."""
    return an.Capsule([-0.3, 0, 2.0], [0.3, 0, 2.0], r, arm=an.ARM_LEFT)


def test_capsule_centre_line_and_caps():
    cap = capsule_x()
    out = an.render(an.AnalyticScene(robot=[cap]), CENTRED)
    # Row 240 looks along y = 0: the centre line is at z = 2 − r, all along the cylinder.
    for u in (320, 250, 390, 402):  # |x| = |u − 320|·1.9/525 ≤ 0.3
        assert out.z_m[240, u] == pytest.approx(1.9, abs=1e-12)
        assert out.depth[240, u] == 1900
        assert out.kind[240, u] == an.KIND_ROBOT and out.primitive[240, u] == 0
    # Beyond the axial end x = 0.3 the hemispherical cap is seen: a ray through x ≈ 0.35 at z ≈ 1.9.
    u_cap = int(round(CENTRED.cx + CENTRED.fx * 0.35 / 1.9))
    assert out.kind[240, u_cap] == an.KIND_ROBOT
    p = pixel_point(out, CENTRED, u_cap, 240)
    assert p[0] > 0.3  # past the cylinder's end
    assert np.linalg.norm(p - cap.end) == pytest.approx(cap.radius, abs=1e-12)
    assert out.z_m[240, u_cap] == pytest.approx(sphere_z(CENTRED, u_cap, 240, cap.end, cap.radius), abs=1e-9)
    # The silhouette ends where the cap does: x_max = 0.3 + r on the tangent ray.
    row = np.flatnonzero(out.kind[240] == an.KIND_ROBOT)
    k_max = an._axis_range(0.3, 2.0, 0.1)[1]
    assert row.max() == int(np.floor(CENTRED.cx + CENTRED.fx * k_max))
    # Column 320 looks along x = 0: the capsule's cross-section circle (y, z) radius r.
    v = np.arange(200, 281)
    col = out.z_m[200:281, 320]
    for vv, z in zip(v, col):
        expected = sphere_z(CENTRED, 320, vv, np.array([0, 0, 2.0]), 0.1)  # the circle x = 0 of the cylinder
        if np.isnan(expected):
            assert np.isnan(z)
        else:
            assert z == pytest.approx(expected, abs=1e-9)


def test_every_capsule_pixel_is_on_its_surface_oblique():
    cap = an.Capsule([-0.2, -0.25, 1.4], [0.3, 0.15, 2.3], 0.07, arm=an.ARM_RIGHT)
    out = an.render(an.AnalyticScene(robot=[cap]), KINECT)
    pts = an.visible_points(out, KINECT, an.KIND_ROBOT)
    assert len(pts) > 1000
    np.testing.assert_allclose(point_segment_distance(pts, cap.start, cap.end), cap.radius, atol=1e-9)
    # Nothing nearer along any ray: a point 0.1 mm in front of each hit is outside the capsule.
    assert (point_segment_distance(pts * (1 - 1e-4 / pts[:, 2:3]), cap.start, cap.end) > cap.radius).all()
    # A capsule along the viewing direction: its near cap faces the camera.
    axial = an.Capsule([0.0, 0.0, 1.5], [0.0, 0.0, 2.5], 0.1, arm=an.ARM_LEFT)
    out = an.render(an.AnalyticScene(robot=[axial]), CENTRED)
    assert out.z_m[240, 320] == pytest.approx(1.4, abs=1e-12)
    pts = an.visible_points(out, CENTRED, an.KIND_ROBOT)
    np.testing.assert_allclose(point_segment_distance(pts, axial.start, axial.end), 0.1, atol=1e-9)


def test_capsule_behind_sphere_is_occluded():
    cap = capsule_x()  # seen 26 px high at z = 2 m
    hand = an.Sphere([0.0, 0.0, 1.5], 0.05)  # silhouette radius 17.5 px, inside the capsule's
    out = an.render(an.AnalyticScene(robot=[cap], obstacles=[hand], background=an.Plane([0, 0, 3], [0, 0, 1])), CENTRED)
    assert out.kind[240, 320] == an.KIND_OBSTACLE
    assert out.z_m[240, 320] == pytest.approx(1.45, abs=1e-12)
    # The whole sphere silhouette is obstacle, the capsule shows on both sides of it.
    rho = CENTRED.fx * 0.05 / np.sqrt(1.5**2 - 0.05**2)
    v, u = np.mgrid[0:480, 0:640]
    inside = np.hypot(u - 320, v - 240) < rho - 1e-6
    outside = np.hypot(u - 320, v - 240) > rho + 1e-6
    assert (out.kind[inside] == an.KIND_OBSTACLE).all() and not (out.kind[outside] == an.KIND_OBSTACLE).any()
    assert out.kind[240, 320 + int(rho) + 3] == an.KIND_ROBOT
    assert out.kind[240, 320 - int(rho) - 3] == an.KIND_ROBOT
    assert out.kind[0, 0] == an.KIND_BACKGROUND
    # Without the sphere those pixels are robot, and everything else is unchanged.
    alone = an.render(an.AnalyticScene(robot=[cap], background=an.Plane([0, 0, 3], [0, 0, 1])), CENTRED)
    assert (alone.kind[inside] == an.KIND_ROBOT).all()
    np.testing.assert_array_equal(alone.kind[outside], out.kind[outside])
    # And a sphere behind the capsule is hidden where the capsule is.
    back = an.render(an.AnalyticScene(robot=[cap], obstacles=[an.Sphere([0, 0, 2.3], 0.15)]), CENTRED)
    assert back.kind[240, 320] == an.KIND_ROBOT and (back.kind == an.KIND_OBSTACLE).any()


# ---------------------------------------------------------------------------------------------
# Boxes


def rot_y(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_box_front_face():
    box = an.Box(centre=[0, 0, 2.0], rotation=np.eye(3), half_extents=[0.2, 0.1, 0.15])
    out = an.render(an.AnalyticScene(objects=[box]), CENTRED)
    assert out.depth[240, 320] == 1850 and out.kind[240, 320] == an.KIND_OBJECT
    # The front face z = 1.85 spans |x| ≤ 0.2, |y| ≤ 0.1: all those pixels read 1850.
    front = np.zeros((480, 640), bool)
    u_half, v_half = 525 * 0.2 / 1.85, 525 * 0.1 / 1.85
    front[
        int(np.ceil(240 - v_half)) : int(np.floor(240 + v_half)) + 1,
        int(np.ceil(320 - u_half)) : int(np.floor(320 + u_half)) + 1,
    ] = True
    np.testing.assert_allclose(out.z_m[front], 1.85, atol=1e-12)
    # Outside the front face, the box's sides (z up to 2.15) are seen: never nearer than 1.85.
    assert np.nanmin(out.z_m) == pytest.approx(1.85, abs=1e-12)
    assert np.nanmax(out.z_m) <= 2.15 + 1e-12


def test_rotated_box():
    R, h = rot_y(np.radians(30)), np.array([0.3, 0.1, 0.15])
    box = an.Box(centre=[0, 0, 2.0], rotation=R, half_extents=h)
    out = an.render(an.AnalyticScene(objects=[box]), CENTRED)
    # The centre ray meets the face −z of the box frame: (t − 2)·cos30° = −h_z.
    assert out.z_m[240, 320] == pytest.approx(2.0 - 0.15 / np.cos(np.radians(30)), abs=1e-12)
    # Every hit is on the box surface, and 0.1 mm nearer along the ray is outside it.
    pts = an.visible_points(out, CENTRED, an.KIND_OBJECT)
    local = (pts - box.centre) @ R
    np.testing.assert_allclose(np.max(np.abs(local) / h, axis=1), 1.0, atol=1e-9)
    nearer = ((pts * (1 - 1e-4 / pts[:, 2:3])) - box.centre) @ R
    assert (np.max(np.abs(nearer) / h, axis=1) > 1.0).all()


# ---------------------------------------------------------------------------------------------
# True distances and visible points


def test_true_arm_distance_sphere_vs_capsule_closed_form():
    cap = capsule_x()
    scene = an.AnalyticScene(
        robot=[cap, an.Capsule([0, 0, 0], [0, 0.01, 1.0], 0.05, arm=an.ARM_RIGHT)],
        obstacles=[an.Sphere([0.0, 0.25, 2.0], 0.05), an.Sphere([0.5, 0.0, 2.0], 0.06)],
    )
    d, p_obs, p_rob = an.true_arm_distance(scene, an.ARM_LEFT)
    # Sphere 1, beyond the cap: 0.2 − 0.1 − 0.06 = 0.04 < sphere 0's 0.25 − 0.1 − 0.05 = 0.1.
    assert d == pytest.approx(0.04, abs=1e-12)
    np.testing.assert_allclose(p_obs, [0.44, 0, 2.0], atol=1e-12)
    np.testing.assert_allclose(p_rob, [0.4, 0, 2.0], atol=1e-12)
    only0 = an.AnalyticScene(robot=[cap], obstacles=scene.obstacles[:1])
    d0, p_obs, p_rob = an.true_arm_distance(only0, an.ARM_LEFT)
    assert d0 == pytest.approx(0.1, abs=1e-12)
    np.testing.assert_allclose(p_obs, [0, 0.2, 2.0], atol=1e-12)
    np.testing.assert_allclose(p_rob, [0, 0.1, 2.0], atol=1e-12)
    # Brute force: the sphere's surface sampled densely against the capsule's surface.
    n = 20000
    k = np.arange(n) + 0.5
    phi, theta = np.arccos(1 - 2 * k / n), np.pi * (1 + 5**0.5) * k
    surface = np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])
    for s in scene.obstacles:
        brute = (point_segment_distance(s.centre + s.radius * surface, cap.start, cap.end) - cap.radius).min()
        d_s, _, _ = an.true_arm_distance(an.AnalyticScene(robot=[cap], obstacles=[s]), an.ARM_LEFT)
        assert d_s <= brute + 1e-12 and brute - d_s < 1e-4
    # The other arm only sees its own capsule; no obstacles at all gives inf.
    d_right, _, p_rob = an.true_arm_distance(scene, an.ARM_RIGHT)
    assert point_segment_distance(p_rob, *[np.array(x, float) for x in ([0, 0, 0], [0, 0.01, 1.0])])[
        0
    ] == pytest.approx(0.05)
    assert d_right > 0.5
    d_none, p_obs, _ = an.true_arm_distance(an.AnalyticScene(robot=[cap]), an.ARM_LEFT)
    assert d_none == np.inf and np.isnan(p_obs).all()
    with pytest.raises(ValueError):
        an.true_arm_distance(scene, an.ARM_BODY)


def test_visible_obstacle_points_bound_the_true_distance():
    cap = capsule_x()
    # Behind and beside the capsule, so its side facing the capsule is also facing the camera
    # (and the capsule does not hide it): closest point c − r·n, n = (0, 0.8, 0.6).
    hand = an.Sphere([0.0, 0.2, 2.15], 0.05)
    scene = an.AnalyticScene(robot=[cap], obstacles=[hand], background=an.Plane([0, 0, 3.5], [0, 0, 1]))
    d_true, p_obs, _ = an.true_arm_distance(scene, an.ARM_LEFT)
    assert d_true == pytest.approx(0.25 - 0.15, abs=1e-12)
    np.testing.assert_allclose(p_obs, [0, 0.16, 2.12], atol=1e-12)
    out = an.render(scene, KINECT)
    pts = an.visible_points(out, KINECT, an.KIND_OBSTACLE)
    assert len(pts) > 100
    np.testing.assert_allclose(np.linalg.norm(pts - hand.centre, axis=1), hand.radius, atol=1e-9)
    d_vis, p_vis, p_rob = an.true_arm_distance(scene, an.ARM_LEFT, pts)
    assert d_true - 1e-12 <= d_vis <= d_true + 0.005
    assert any(np.array_equal(p_vis, p) for p in pts)
    assert point_segment_distance(p_rob, cap.start, cap.end)[0] == pytest.approx(cap.radius, abs=1e-12)
    assert np.linalg.norm(p_vis - p_rob) == pytest.approx(d_vis, abs=1e-12)


# ---------------------------------------------------------------------------------------------
# The test robot's skeleton


Q_TEST = np.array([0.3, -0.5, 0.8, -0.2, 0.4, -0.6])


@pytest.fixture(scope="module")
def skeleton(test_robot):
    T = look_at(eye_base=np.array([2.0, 0, 0.6]), target_base=np.array([0.2, 0, 0.6]))
    return test_robot.skeleton.compute(Q_TEST, T)


def test_robot_capsules_from_skeleton(skeleton):
    caps = an.robot_capsules(skeleton, 0.05)
    assert len(caps) == len(skeleton.segment_names) == 8
    assert [c.arm for c in caps] == list(skeleton.segment_arm)
    assert [c.segment for c in caps] == list(range(8))
    movable = an.robot_capsules(skeleton, 0.05, segments=skeleton.segment_movable)
    assert [c.segment for c in movable] == list(np.flatnonzero(skeleton.segment_movable))
    radii = np.linspace(0.03, 0.1, 8)
    picked = an.robot_capsules(skeleton, radii, segments=[5, 2])
    assert [(c.segment, c.radius, c.arm) for c in picked] == [(5, radii[5], 2), (2, radii[2], 1)]
    np.testing.assert_array_equal(picked[0].start, skeleton.segment_start_camera[5])
    np.testing.assert_array_equal(picked[0].end, skeleton.segment_end_camera[5])
    with pytest.raises(ValueError):
        an.robot_capsules(skeleton, radii[:3])
    with pytest.raises(ValueError):
        an.robot_capsules(skeleton, 0.05, segments=[8])


@pytest.mark.parametrize("radius", [0.05, "per-segment"])
def test_robot_pixels_lie_on_their_capsules(skeleton, radius):
    radii = np.linspace(0.03, 0.08, 8) if radius == "per-segment" else radius
    caps = an.robot_capsules(skeleton, radii)
    hand = an.Sphere(skeleton.end_effectors_camera[0] + np.array([0.0, 0.0, -0.15]), 0.06)
    wall = an.Plane(point=[0, 0, 3.0], normal=[0, 0, 1])
    out = an.render(an.AnalyticScene(robot=caps, obstacles=[hand], background=wall), KINECT)
    robot = out.kind == an.KIND_ROBOT
    assert robot.sum() > 5000
    assert (out.kind == an.KIND_OBSTACLE).sum() > 500
    v, u = np.nonzero(robot)
    pts = (
        np.column_stack([(u - KINECT.cx) / KINECT.fx, (v - KINECT.cy) / KINECT.fy, np.ones(len(u))])
        * out.z_m[v, u][:, None]
    )
    seen = set()
    for i, cap in enumerate(caps):
        mine = out.primitive[v, u] == i
        if mine.any():
            seen.add(i)
            dist = point_segment_distance(pts[mine], cap.start, cap.end)
            np.testing.assert_allclose(dist, cap.radius, atol=1e-6)
            # Not inside any other capsule (otherwise that one would have been hit first).
            for j, other in enumerate(caps):
                assert (point_segment_distance(pts[mine], other.start, other.end) >= other.radius - 1e-9).all()
    assert len(seen) >= 6
    # Robot pixels are exactly where the robot is hit: the depth image and visible_points agree.
    np.testing.assert_allclose(an.visible_points(out, KINECT, an.KIND_ROBOT), pts, atol=1e-12)
    assert (out.depth[robot] == np.rint(out.z_m[robot] * 1000)).all()
    assert (out.kind == an.KIND_BACKGROUND).sum() + robot.sum() + (out.kind == an.KIND_OBSTACLE).sum() == 640 * 480


def no_windows(monkeypatch) -> None:
    """Make render() intersect every primitive with every pixel's ray."""
    for name in ("_capsule_window", "_box_window"):
        monkeypatch.setattr(an, name, lambda primitive, camera: an._full(camera))
    monkeypatch.setattr(an, "_ball_window", lambda centre, r, camera: an._full(camera))


def test_windowed_rendering_matches_full_image_rays(skeleton, monkeypatch):
    """The per-primitive pixel windows are conservative: rendering with every primitive on the
    whole image gives the same result."""
    caps = an.robot_capsules(skeleton, 0.06)
    scene = an.AnalyticScene(
        robot=caps,
        obstacles=[an.Sphere(skeleton.end_effectors_camera[1] + [0, 0.05, -0.1], 0.07)],
        objects=[an.Box(skeleton.end_effectors_camera[0] + [0, 0, -0.05], rot_y(0.4), [0.05, 0.04, 0.03])],
        background=an.Plane([0, 0, 3.2], [0.1, -0.2, 1]),
    )
    windowed = an.render(scene, KINECT)
    no_windows(monkeypatch)
    full = an.render(scene, KINECT)
    np.testing.assert_array_equal(windowed.kind, full.kind)
    np.testing.assert_array_equal(windowed.primitive, full.primitive)
    np.testing.assert_array_equal(windowed.depth, full.depth)
    assert (windowed.kind == an.KIND_OBJECT).any()


def test_primitive_validation():
    with pytest.raises(ValueError):
        an.Sphere([0, 0, 1], -0.1)
    with pytest.raises(ValueError):
        an.Capsule([0, 0], [0, 0, 1], 0.1, 1)
    with pytest.raises(ValueError):
        an.Box([0, 0, 1], np.diag([1.0, 1.0, -1.0]), [0.1, 0.1, 0.1])
    with pytest.raises(ValueError):
        an.Plane([0, 0, 1], [0, 0, 0])


@pytest.mark.parametrize("seed", range(4))
def test_windowed_rendering_matches_full_image_random_scenes(seed, monkeypatch):
    """Random primitives, some reaching behind the camera or off the image edges."""
    rng = np.random.default_rng(seed)
    caps = [
        an.Capsule(a, a + rng.normal(size=3) * 0.4, rng.uniform(0.02, 0.15), arm=1)
        for a in rng.uniform([-1.5, -1.0, -0.5], [1.5, 1.0, 3.0], (12, 3))
    ]
    spheres = [an.Sphere(c, rng.uniform(0.02, 0.3)) for c in rng.uniform([-1.5, -1.0, -0.3], [1.5, 1.0, 3.0], (5, 3))]
    boxes = [
        an.Box(c, rot_y(rng.uniform(0, 3)), rng.uniform(0.02, 0.2, 3))
        for c in rng.uniform([-1, -1, 0.2], [1, 1, 3], (3, 3))
    ]
    scene = an.AnalyticScene(robot=caps, obstacles=spheres, objects=boxes)
    camera = CameraConfig(width=160, height=120, fx=131.25, fy=131.25, cx=79.5, cy=59.5)
    windowed = an.render(scene, camera)
    no_windows(monkeypatch)
    full = an.render(scene, camera)
    np.testing.assert_array_equal(windowed.primitive, full.primitive)
    np.testing.assert_array_equal(windowed.kind, full.kind)
    np.testing.assert_array_equal(windowed.z_m, full.z_m)
