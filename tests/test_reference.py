"""The numpy reference pipeline (docs/pipeline.md) against hand-computable ground truth: each stage
on tiny inputs, then whole frames of a ray-cast scene of small spheres around the test robot."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.camera import look_at
from baxter_guard.config import CameraConfig, GuardConfig
from baxter_guard.result import LABEL_NONE, LABEL_OBJECT, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT
from baxter_guard.testing.reference import (
    ReferencePipeline,
    cloud_from_depth,
    collision_pair,
    distance_to_segments,
    filter_collision,
    kmeans_continuous,
    nearest_segment_point,
    neighbourhood_distances,
    point_segment_distance,
    robot_superpixels,
    roi,
    seed_means,
    sphere_distances,
    update_spheres,
)


def on_x(*xs: float) -> np.ndarray:
    """Points on the camera x axis."""
    return np.array([[x, 0.0, 0.0] for x in xs])


# --- stage 2: cloud (eq. 1) ---------------------------------------------------------------------


def test_cloud_from_depth_is_eq_1_in_raster_order_without_invalid_readings():
    camera = CameraConfig(width=4, height=3, fx=2.0, fy=4.0, cx=1.5, cy=1.0, min_depth_m=0.5, max_depth_m=4.0)
    depth = np.array(
        [
            [1000, 0, 400, 5000],  # 0 = no reading, 0.4 m < min, 5 m > max
            [0, 500, 0, 0],  # exactly min_depth: valid
            [0, 0, 0, 4000],
        ],  # exactly max_depth: valid
        dtype=np.uint16,
    )
    points, pixels = cloud_from_depth(depth, camera)
    assert pixels.tolist() == [0, 5, 11]
    expected = [
        [(0 - 1.5) * 1.0 / 2.0, (0 - 1.0) * 1.0 / 4.0, 1.0],
        [(1 - 1.5) * 0.5 / 2.0, (1 - 1.0) * 0.5 / 4.0, 0.5],
        [(3 - 1.5) * 4.0 / 2.0, (2 - 1.0) * 4.0 / 4.0, 4.0],
    ]
    np.testing.assert_allclose(points, expected, rtol=0, atol=1e-15)
    assert points.dtype == np.float64


# --- stage 3: distances (eq. 6, exact) -----------------------------------------------------------


@pytest.mark.parametrize(
    "p, distance, closest",
    [
        ([0.5, 1.0, 0.0], 1.0, [0.5, 0.0, 0.0]),  # interior
        ([-1.0, 0.0, 0.0], 1.0, [0.0, 0.0, 0.0]),  # beyond a
        ([4.0, 4.0, 0.0], 5.0, [1.0, 0.0, 0.0]),  # beyond b
        ([0.25, 0.0, 0.0], 0.0, [0.25, 0.0, 0.0]),  # on it
    ],
)
def test_point_segment_distance(p, distance, closest):
    a, b = np.zeros(3), np.array([1.0, 0.0, 0.0])
    assert point_segment_distance(np.array([p]), a, b)[0] == pytest.approx(distance, abs=1e-15)
    np.testing.assert_allclose(nearest_segment_point(np.array([p]), a, b)[0], closest, atol=1e-15)


def test_point_segment_distance_of_a_zero_length_segment_is_to_its_point():
    a = np.array([1.0, 1.0, 1.0])
    points = np.array([[1.0, 1.0, 3.0], [4.0, 5.0, 1.0]])
    np.testing.assert_allclose(point_segment_distance(points, a, a.copy()), [2.0, 5.0])
    np.testing.assert_array_equal(nearest_segment_point(points, a, a.copy()), [a, a])
    # One segment per point, the second degenerate.
    starts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    ends = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    points = np.array([[0.5, 1.0, 0.0], [1.0, 1.0, 3.0]])
    np.testing.assert_allclose(point_segment_distance(points, starts, ends), [1.0, 2.0])
    np.testing.assert_array_equal(nearest_segment_point(points, starts, ends), [[0.5, 0.0, 0.0], [1.0, 1.0, 1.0]])


def test_distance_to_segments_takes_the_nearest_and_breaks_ties_low():
    starts = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    ends = np.array([[1.0, 0.0, 0.0], [1.0, 2.0, 0.0]])
    d, segment = distance_to_segments(np.array([[0.5, 1.5, 0.0], [0.5, 1.0, 0.0]]), starts, ends)
    np.testing.assert_allclose(d, [0.5, 1.0])
    assert segment.tolist() == [1, 0]  # the second point is equidistant
    d, segment = distance_to_segments(np.zeros((1, 3)), np.empty((0, 3)), np.empty((0, 3)))
    assert d[0] == np.inf and segment[0] == -1


def test_roi_is_strictly_nearer_than_its_radius():
    points = np.array([[0.5, 0.0, 0.3], [0.5, 0.0, 0.5], [1.3, 0.0, 0.0], [-0.45, 0.0, 0.0]])
    in_roi, d = roi(points, np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]]), 0.5)
    np.testing.assert_allclose(d, [0.3, 0.5, 0.3, 0.45])
    assert in_roi.tolist() == [True, False, True, True]


# --- stage 4: continuous k-means (eq. 8, Remark 4) -----------------------------------------------


def test_seeding_is_farthest_point_sampling_from_the_point_nearest_the_centroid():
    points = on_x(0.0, 1.0, 2.0, 10.0)  # centroid 3.25: nearest is 2
    np.testing.assert_array_equal(seed_means(points, 3), on_x(2.0, 10.0, 0.0))  # 10 is 8 from 2; then 0 (2 from 2)
    np.testing.assert_array_equal(seed_means(points, 3), seed_means(points.copy(), 3))


def test_seeding_with_fewer_points_than_means_copies_seed_0_and_those_stay_empty():
    points = on_x(0.0, 1.0, 3.0)  # centroid 4/3: nearest is 1
    np.testing.assert_array_equal(seed_means(points, 5), on_x(1.0, 3.0, 0.0, 1.0, 1.0))
    km = kmeans_continuous(points, None, 5, 10, 1e-4)
    assert km.labels.tolist() == [2, 0, 1]
    np.testing.assert_array_equal(km.means, on_x(1.0, 3.0, 0.0, 1.0, 1.0))


def test_kmeans_two_separated_blobs_gives_their_centroids_and_continues_in_one_iteration():
    rng = np.random.default_rng(7)
    a = rng.normal([0.0, 0.0, 1.0], 0.02, (60, 3))
    b = rng.normal([0.5, 0.1, 1.2], 0.02, (40, 3))
    points = np.concatenate([a, b])[rng.permutation(100)]
    in_a = np.isin(points, a).all(axis=1)
    km = kmeans_continuous(points, None, 2, 10, 1e-4)
    assert len(set(km.labels[in_a])) == 1 and len(set(km.labels[~in_a])) == 1
    assert km.labels[in_a][0] != km.labels[~in_a][0]
    np.testing.assert_allclose(km.means[km.labels[in_a][0]], a.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(km.means[km.labels[~in_a][0]], b.mean(axis=0), atol=1e-12)
    again = kmeans_continuous(points, km.means, 2, 10, 1e-4)
    assert again.iterations == 1
    np.testing.assert_array_equal(again.labels, km.labels)
    np.testing.assert_array_equal(again.means, km.means)


def test_an_empty_cluster_takes_the_point_farthest_from_its_mean():
    points = on_x(0.0, 1.0, 2.0, 3.0, 10.0)
    km = kmeans_continuous(points, on_x(2.0, 100.0), 2, 10, 1e-4)  # nothing is nearest 100
    assert km.labels.tolist() == [0, 0, 0, 0, 1]
    np.testing.assert_allclose(km.means, on_x(1.5, 10.0))


def test_empty_cluster_rule_breaks_ties_towards_the_lowest_point_and_fills_in_index_order():
    # 0 and 4 are both 2 from the mean 2: point 0 moves to the first empty cluster (1); 4 then
    # is the farthest of the clusters with >= 2 points and goes to cluster 2.
    km = kmeans_continuous(on_x(0.0, 4.0, 2.0, 2.5), on_x(2.0, 50.0, 60.0), 3, 1, 1e-4)
    assert km.labels.tolist() == [1, 2, 0, 0]
    np.testing.assert_allclose(km.means, on_x(2.25, 0.0, 4.0))
    assert km.iterations == 1


def test_kmeans_reseeds_when_the_number_of_means_changes():
    points = on_x(0.0, 1.0, 2.0, 10.0)
    km = kmeans_continuous(points, on_x(0.0, 5.0, 9.0), 2, 1, 1e-4)  # 3 previous means, k = 2
    assert km.labels.tolist() == [0, 0, 0, 1]  # from the seeds 2 and 10
    np.testing.assert_allclose(km.means, on_x(1.0, 10.0))


def test_kmeans_without_points_keeps_the_means():
    means = on_x(1.0, 2.0)
    km = kmeans_continuous(np.empty((0, 3)), means, 2, 10, 1e-4)
    assert km.labels.shape == (0,) and km.iterations == 0
    np.testing.assert_array_equal(km.means, means)


# --- stages 5-6: robot superpixels (eq. 9) and the sphere model (eq. 10) -------------------------


def test_robot_superpixels_by_their_nearest_point():
    is_robot = robot_superpixels(np.array([0, 0, 1, 2]), np.array([0.1, 0.03, 0.2, 0.049]), 4, 0.05)
    assert is_robot.tolist() == [True, False, True, False]  # superpixel 3 is empty


def test_sphere_filter_eq_10_over_three_frames_and_the_min_points_rule():
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    near = np.column_stack([np.linspace(0.0, 0.05, 25), np.zeros(25), np.zeros(25)])  # max distance 0.05
    few = centres[1] + np.column_stack([np.zeros(5), np.full(5, 0.2), np.zeros(5)])
    points = np.concatenate([near, few])
    k_star = np.array([0] * 25 + [1] * 5)
    radii = np.array([0.0, 0.02])
    expected = [0.005, 0.0095, 0.01355]  # 0.9 r + 0.1 * 0.05, from 0
    for frame in range(3):
        radii, counts = update_spheres(points, k_star, centres, radii, 0.9, 20)
        assert radii[0] == pytest.approx(expected[frame], abs=1e-15)
        assert radii[1] == 0.02  # 5 < T_k points: not updated
        assert counts.tolist() == [25, 5]


def test_sphere_raw_radius_is_the_quantile_distance():
    centres = np.zeros((2, 3))
    distances = np.random.default_rng(3).permutation(np.arange(1, 21) / 100.0)  # 0.01 .. 0.20 m, shuffled
    points = np.concatenate([np.column_stack([distances, np.zeros(20), np.zeros(20)]), [[0.0, 0.3, 0.0]]])
    k_star = np.array([0] * 20 + [1])
    for q, expected in ((1.0, 0.20), (0.75, 0.15), (0.5, 0.10), (0.01, 0.01)):
        radii, _ = update_spheres(points, k_star, centres, np.zeros(2), 0.0, 1, q)
        assert radii == pytest.approx([expected, 0.3], abs=1e-15)  # the ceil(20 q)-th smallest; one point is itself


# --- stage 9: collision pair and filter (§3.5, eq. 13) -------------------------------------------


def test_collision_pair_against_spheres():
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    radii = np.array([0.1, 0.5])
    points = np.array([[0.0, 2.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 0.0]])  # deltas 1.736, 0.5, 0.5
    pair = collision_pair(points, lambda p: sphere_distances(p, centres, radii))
    assert pair.distance == pytest.approx(0.5)
    assert pair.part == 1
    np.testing.assert_allclose(pair.p_obstacle, [1.0, 1.0, 0.0])
    np.testing.assert_allclose(pair.p_robot, [1.0, 0.5, 0.0])
    # A point at a sphere's centre: the robot point is the centre itself.
    delta, k, robot = sphere_distances(np.array([[1.0, 0.0, 0.0]]), centres, radii)
    assert delta[0] == -0.5 and k[0] == 1
    np.testing.assert_array_equal(robot[0], centres[1])


def test_collision_pair_against_a_neighbourhood_of_segments():
    starts, ends = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    points = np.array([[2.0, 0.0, 0.0], [0.5, 0.0, 0.5]])  # d = 1, 0.5
    pair = collision_pair(points, lambda p: neighbourhood_distances(p, starts, ends, 0.2))
    assert pair.distance == pytest.approx(0.3)
    np.testing.assert_allclose(pair.p_robot, [0.5, 0.0, 0.2])


def test_collision_filter_eq_13():
    p1, p2, p3 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    f1 = filter_collision(None, p1, 0.7)
    f2 = filter_collision(f1, p2, 0.7)
    f3 = filter_collision(f2, p3, 0.7)
    np.testing.assert_array_equal(f1, p1)
    np.testing.assert_allclose(f2, [0.7, 0.3, 0.0])
    np.testing.assert_allclose(f3, [0.49, 0.21, 0.3])


# --- whole frames: a ray-cast scene of spheres around the test robot -----------------------------

CAMERA = CameraConfig(width=320, height=240, fx=262.5, fy=262.5, cx=159.5, cy=119.5)
T_CAMERA_BASE = look_at(eye_base=[2.0, 0.0, 0.6], target_base=[0.2, 0.0, 0.6])
RHO = 0.04  # radius of every blob
ROBOT = np.array([0.15, 0.2, 0.8])  # centred on the left forearm (left_link2 -> left_link3) at x_24
OBSTACLE = np.array([0.15, 0.2, 1.0])  # its surface 0.12 above the robot blob's
OBJECT = np.array([0.5, 0.32, 0.8])  # 0.12 beside the left tool
OTHER = np.array([0.25, 0.0, 0.1])  # beside the body, far from every movable link and tool
FAR = np.array([0.15, 0.9, 0.8])  # 0.66 from the skeleton: outside the ROI
X24 = 24  # the interpolation point (0.15, 0.2, 0.8), see test_skeleton_of_the_scene


def to_camera(p_base: np.ndarray) -> np.ndarray:
    return T_CAMERA_BASE[:3, :3] @ p_base + T_CAMERA_BASE[:3, 3]


def render(*centres_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Depth image (mm) of spheres of radius RHO, ray-cast through each pixel centre, and the
    index of the sphere seen at each pixel (-1 none)."""
    v, u = np.mgrid[0 : CAMERA.height, 0 : CAMERA.width]
    rays = np.dstack([(u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy, np.ones(u.shape)])  # z = 1
    depth = np.full(u.shape, np.inf)
    owner = np.full(u.shape, -1)
    for i, centre in enumerate(centres_base):
        c = to_camera(centre)
        a, b, cc = (rays**2).sum(-1), (rays @ c), c @ c - RHO**2
        disc = b**2 - a * cc
        z = np.where(disc >= 0, (b - np.sqrt(np.maximum(disc, 0))) / a, np.inf)
        nearer = z < depth
        depth[nearer], owner[nearer] = z[nearer], i
    return np.where(np.isfinite(depth), np.round(depth * 1000), 0).astype(np.uint16), owner


@pytest.fixture
def pipeline(test_robot):
    def make(**sections) -> ReferencePipeline:
        sections.setdefault("method", {"name": "proposed"})  # the reference implements the paper's method
        sections.setdefault("self_identification", {"robot_threshold_m": 0.08})  # the hand-made scene's d_TH
        config = GuardConfig(camera=CAMERA, **sections)
        return ReferencePipeline(config, test_robot, T_CAMERA_BASE)

    return make


def q0(robot) -> np.ndarray:
    return np.zeros(len(robot.joint_names))


def left_spheres(robot) -> np.ndarray:
    """The x_k on the left arm's movable links at q = 0."""
    frame = robot.skeleton.compute(q0(robot), T_CAMERA_BASE)
    return np.flatnonzero((frame.point_arm == 1) & frame.point_movable)


def test_skeleton_of_the_scene(test_robot):
    frame = test_robot.skeleton.compute(q0(test_robot), np.eye(4))
    np.testing.assert_allclose(frame.points_camera[X24], ROBOT, atol=1e-12)
    assert frame.segment_arm[frame.point_segment[X24]] == 1 and frame.point_movable[X24]


def expected_distance(obstacle_centre: np.ndarray, result, spheres: np.ndarray) -> float:
    """Analytic nearest distance from a blob's surface to the sphere model of the result."""
    x = result.sphere_centres_camera[spheres]
    return float(np.min(np.linalg.norm(x - to_camera(obstacle_centre), axis=1) - RHO - result.sphere_radii[spheres]))


def test_proposed_method_labels_the_scene_and_finds_the_collision_pair(pipeline, test_robot):
    depth, owner = render(ROBOT, OBSTACLE, OBJECT, OTHER, FAR)
    guard = pipeline()
    result = guard.step(depth, q0(test_robot), 0.5, index=3)
    assert (result.index, result.t) == (3, 0.5)
    assert result.labels.shape == depth.shape and result.labels.dtype == np.uint8
    for i, label in enumerate([LABEL_ROBOT, LABEL_OBSTACLE, LABEL_OBJECT, LABEL_OTHER, LABEL_NONE]):
        assert (owner == i).sum() > 50
        assert (result.labels[owner == i] == label).all(), i
    assert (result.labels[owner < 0] == LABEL_NONE).all()
    assert result.valid_points == (owner >= 0).sum()
    assert result.roi_points == ((owner >= 0) & (owner < 4)).sum()
    assert result.robot_points == (owner == 0).sum()
    # Superpixels: k_s of them, sizes add up, obstacles belong to the left arm only.
    assert result.superpixel_means_camera.shape == (30, 3) and result.superpixel_labels.shape == (30,)
    assert result.superpixel_sizes.sum() == result.roi_points
    assert set(result.superpixel_obstacle_arms[result.superpixel_labels == LABEL_OBSTACLE]) == {1}
    assert guard.last_iterations >= 1
    # Sphere model after its first update (eq. 10 from 0): 0.1 * 0.04 at x_24.
    assert result.sphere_counts[X24] >= 20
    assert result.sphere_radii[X24] == pytest.approx(0.1 * RHO, abs=2e-4)
    assert result.sphere_counts.sum() == result.robot_points
    # Collision pair of the left arm; none for the right arm.
    left = result.arms["left"]
    spheres = left_spheres(test_robot)
    assert left.obstacle_points == (owner == 1).sum()
    assert left.distance_raw == pytest.approx(0.2 - RHO - 0.1 * RHO, abs=0.005)
    assert left.distance_raw == pytest.approx(expected_distance(OBSTACLE, result, spheres), abs=0.005)
    assert left.distance == left.distance_raw  # first frame: p*_co = p_co
    np.testing.assert_array_equal(left.p_obstacle_camera, left.p_obstacle_raw_camera)
    assert left.sphere == X24
    np.testing.assert_allclose(left.p_robot_camera, to_camera(ROBOT + [0, 0, 0.1 * RHO]), atol=0.003)
    np.testing.assert_allclose(left.p_obstacle_camera, to_camera(OBSTACLE - [0, 0, RHO]), atol=0.01)
    assert result.arms["right"].distance is None and result.arms["right"].obstacle_points == 0
    assert set(result.timings_ms) == {
        "skeleton",
        "roi",
        "superpixels",
        "self_identification",
        "obstacles",
        "collision",
        "total",
    }


def test_sphere_radii_and_collision_filter_over_frames_and_reset(pipeline, test_robot):
    guard = pipeline()
    q = q0(test_robot)
    spheres = left_spheres(test_robot)
    raws = []
    for frame, lift in enumerate([0.0, 0.02, 0.04]):
        result = guard.step(render(ROBOT, OBSTACLE + [0, 0, lift])[0], q, frame / 30, frame)
        left = result.arms["left"]
        raws.append(left.p_obstacle_raw_camera)
        assert result.sphere_radii[X24] == pytest.approx((1 - 0.9 ** (frame + 1)) * RHO, abs=3e-4)
        assert left.distance_raw == pytest.approx(
            expected_distance(OBSTACLE + [0, 0, lift], result, spheres), abs=0.005
        )
        if frame == 1:
            np.testing.assert_allclose(left.p_obstacle_camera, 0.7 * raws[0] + 0.3 * raws[1], atol=1e-12)
        if frame == 2:
            np.testing.assert_allclose(
                left.p_obstacle_camera, 0.7 * (0.7 * raws[0] + 0.3 * raws[1]) + 0.3 * raws[2], atol=1e-12
            )
        # The filtered distance is p*_co's against the same spheres.
        x, r = result.sphere_centres_camera[spheres], result.sphere_radii[spheres]
        assert left.distance == pytest.approx(np.min(np.linalg.norm(x - left.p_obstacle_camera, axis=1) - r), abs=1e-12)
    # The obstacle disappears: no pair, and the filter restarts when it comes back.
    gone = guard.step(render(ROBOT)[0], q, 0.1, 3)
    assert gone.arms["left"].distance is None and gone.arms["left"].p_obstacle_camera is None
    back = guard.step(render(ROBOT, OBSTACLE)[0], q, 0.13, 4).arms["left"]
    np.testing.assert_array_equal(back.p_obstacle_camera, back.p_obstacle_raw_camera)
    # reset() forgets the radii (and everything else): the first frame again.
    guard.reset()
    again = guard.step(render(ROBOT, OBSTACLE)[0], q, 0.0, 0)
    first = pipeline().step(render(ROBOT, OBSTACLE)[0], q, 0.0, 0)
    np.testing.assert_array_equal(again.sphere_radii, first.sphere_radii)
    np.testing.assert_array_equal(again.labels, first.labels)
    assert again.arms["left"].distance == first.arms["left"].distance


def test_continuity_on_the_same_frame_converges_in_one_iteration(pipeline, test_robot):
    guard = pipeline(superpixels={"count": 10, "max_iterations": 100})
    depth = render(ROBOT, OBSTACLE, OBJECT)[0]
    first = guard.step(depth, q0(test_robot), 0.0)
    means = guard.means.copy()
    second = guard.step(depth, q0(test_robot), 0.1)
    assert guard.last_iterations == 1
    np.testing.assert_array_equal(second.superpixel_means_camera, means)
    np.testing.assert_array_equal(second.labels, first.labels)


def test_a_frame_without_roi_points_labels_nothing_and_keeps_the_means(pipeline, test_robot):
    guard = pipeline()
    empty = guard.step(np.zeros((CAMERA.height, CAMERA.width), np.uint16), q0(test_robot), 0.0)
    assert empty.roi_points == 0 and (empty.labels == 0).all()
    assert np.isnan(empty.superpixel_means_camera).all() and (empty.superpixel_sizes == 0).all()
    assert empty.arms["left"].distance is None
    guard.step(render(ROBOT, OBSTACLE)[0], q0(test_robot), 0.1)
    means = guard.means.copy()
    kept = guard.step(np.zeros((CAMERA.height, CAMERA.width), np.uint16), q0(test_robot), 0.2)
    np.testing.assert_array_equal(kept.superpixel_means_camera, means)
    assert guard.last_iterations == 0


def test_previous_method_with_a_radius_beyond_the_gap_takes_the_obstacle_for_robot(pipeline, test_robot):
    depth, owner = render(ROBOT, OBSTACLE)
    result = pipeline(method={"name": "previous", "previous_radius_m": 0.3}).step(depth, q0(test_robot), 0.0)
    assert (result.labels[owner >= 0] == LABEL_ROBOT).all()
    assert result.robot_points == result.roi_points == (owner >= 0).sum()
    assert result.arms["left"].distance is None and result.arms["right"].distance is None
    assert result.superpixel_means_camera.shape == (0, 3) and result.superpixel_labels.shape == (0,)
    assert (result.sphere_radii == 0).all() and (result.sphere_counts == 0).all()


def test_previous_method_with_a_small_radius_finds_the_obstacle(pipeline, test_robot):
    depth, owner = render(ROBOT, OBSTACLE)
    result = pipeline(method={"name": "previous", "previous_radius_m": 0.05}).step(depth, q0(test_robot), 0.0)
    assert (result.labels[owner == 0] == LABEL_ROBOT).all()
    assert (result.labels[owner == 1] == LABEL_OBSTACLE).all()
    left = result.arms["left"]
    assert left.sphere is None and left.obstacle_points == (owner == 1).sum()
    # Nearest obstacle point (0.15, 0.2, 0.96) is 0.16 from the forearm; the robot is 0.05 around it.
    assert left.distance_raw == pytest.approx(0.16 - 0.05, abs=0.005)
    np.testing.assert_allclose(left.p_robot_raw_camera, to_camera(ROBOT + [0, 0, 0.05]), atol=0.01)
    assert result.arms["right"].distance is None


@pytest.mark.parametrize(
    "depth, q, message",
    [
        (np.zeros((240, 320), np.float32), None, "uint16"),
        (np.zeros((480, 640), np.uint16), None, r"shape \(240, 320\).*\(480, 640\)"),
        (None, np.zeros(5), "6 joint positions.*shape \\(5,\\)"),
        (None, np.zeros(6, np.float32), "float32"),
        (None, np.array([0, 0, np.nan, 0, 0, 0]), "finite"),
    ],
)
def test_inputs_are_validated(pipeline, test_robot, depth, q, message):
    depth = np.zeros((240, 320), np.uint16) if depth is None else depth
    q = q0(test_robot) if q is None else q
    with pytest.raises(ValueError, match=message):
        pipeline().step(depth, q, 0.0)
