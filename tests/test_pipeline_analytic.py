"""The C++ pipeline on analytic scenes (no renderer needed): ROI counts, robot/obstacle
separation, sphere radii, collision distance, the object to operate, and the previous method's
failure of Fig. 14-15."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.config import GuardConfig, config_from_dict
from baxter_guard.guard import Guard
from baxter_guard.result import LABEL_OBJECT, LABEL_OBSTACLE, LABEL_ROBOT
from baxter_guard.testing.analytic import KIND_OBJECT, KIND_OBSTACLE, KIND_ROBOT, true_arm_distance, visible_points
from scenes import CAPSULE_RADIUS, T_CAMERA_BASE, TEST_ROBOT_THRESHOLD_M, joints, rendered


def run(robot, config: GuardConfig, depth: np.ndarray, frames: int):
    guard = Guard(config, robot, T_camera_base=T_CAMERA_BASE)
    q = joints(robot)
    for i in range(frames):
        result = guard.step(depth, q, i / 30)
    return result


@pytest.fixture(scope="module")
def fine_config() -> GuardConfig:
    return config_from_dict({"skeleton": {"spacing_m": 0.02}})


@pytest.fixture(scope="module")
def fine_robot(fine_config):
    from baxter_guard.config import RobotConfig
    from baxter_guard.robot import load_robot
    from conftest import URDF_DIR

    return load_robot(
        RobotConfig(name="test_dual_arm", urdf=URDF_DIR / "test_dual_arm.urdf"), fine_config.skeleton.spacing_m
    )


def test_roi_point_count_matches_an_independent_count(test_robot):
    config = GuardConfig()
    scene, skeleton, image = rendered(test_robot, config.camera)
    result = run(test_robot, config, image.depth, 1)
    # Every valid pixel's point (from the depth actually given, eq. 1) against every segment.
    v, u = np.nonzero(image.depth > 0)
    z = image.depth[v, u] * 1e-3
    p = np.column_stack([(u - 319.5) * z / 525, (v - 239.5) * z / 525, z])
    a, b = skeleton.segment_start_camera, skeleton.segment_end_camera
    t = np.clip(np.einsum("nsj,sj->ns", p[:, None] - a, b - a) / np.einsum("sj,sj->s", b - a, b - a), 0, 1)
    d = np.linalg.norm(p[:, None] - (a + t[..., None] * (b - a)), axis=2).min(axis=1)
    assert result.valid_points == len(p)
    assert abs(result.roi_points - int((d < 0.4).sum())) <= 3  # float32 vs float64 at the boundary
    assert result.roi_points > 5000


def test_robot_and_obstacle_are_separated_and_the_distance_is_right(fine_robot, fine_config):
    scene, skeleton, image = rendered(fine_robot, fine_config.camera, gap_m=0.10)
    result = run(fine_robot, fine_config, image.depth, 60)
    robot_px = image.kind == KIND_ROBOT
    obstacle_px = image.kind == KIND_OBSTACLE
    labels = result.labels
    assert (labels[robot_px & (image.depth > 0)] == LABEL_ROBOT).mean() > 0.97
    assert (labels[obstacle_px] == LABEL_OBSTACLE).mean() > 0.95
    # Collision distance: the visible obstacle points against the true capsule surface.
    truth, _, _ = true_arm_distance(scene, 1, visible_points(image, fine_config.camera, KIND_OBSTACLE))
    left = result.arms["left"]
    assert left.distance is not None and left.distance_raw is not None
    assert abs(left.distance_raw - truth) < 0.01
    assert abs(left.distance - truth) < 0.01
    assert result.arms["right"].distance is None  # 0.4 m away from the right arm's links
    # The obstacle point reported is one of the obstacle's visible points; smoothed within the noise
    # margin, it lies a few millimetres off a curved outline of exact depth.
    assert np.linalg.norm(left.p_obstacle_raw_camera - scene.obstacles[0].centre) < 0.05 + 0.005
    raw = run(
        fine_robot,
        config_from_dict({**fine_config.model_dump(mode="json"), "collision": {"smooth_depth": False}}),
        image.depth,
        60,
    )
    assert np.linalg.norm(raw.arms["left"].p_obstacle_raw_camera - scene.obstacles[0].centre) < 0.05 + 1e-3


def test_sphere_radii_converge_to_the_cylinder_radius(fine_robot, fine_config):
    _, skeleton, image = rendered(fine_robot, fine_config.camera, with_object=False, with_obstacle=False)
    result = run(fine_robot, fine_config, image.depth, 80)
    movable = skeleton.point_movable & (result.sphere_counts >= fine_config.sphere_model.min_points)
    assert movable.sum() > 20
    radii = result.sphere_radii[movable]
    # r_k is the ceil(q n)-th smallest distance of the sphere's n points to x_k (radius_quantile q =
    # 0.75; the paper's max is q = 1). On a cylinder of radius r the points of x_k lie within
    # spacing/2 of it along the axis, so r_k = sqrt(r^2 + (q spacing/2)^2): r + 0.70 mm here (the
    # max would give r + 1.23 mm); depth rounded to millimetres moves it by a fraction of that.
    quantile_radius = np.hypot(
        CAPSULE_RADIUS, fine_config.sphere_model.radius_quantile * fine_config.skeleton.spacing_m / 2
    )
    assert np.median(radii) == pytest.approx(quantile_radius, abs=3e-4)
    assert (np.abs(radii - CAPSULE_RADIUS) < 0.005).mean() > 0.8


def test_object_near_the_end_effector_is_not_an_obstacle(test_robot):
    """Eq. 11: the paper's object to operate is any superpixel whose mean is within d_pd of an end-effector."""
    config = config_from_dict(
        {"method": {"name": "proposed"}, "self_identification": {"robot_threshold_m": TEST_ROBOT_THRESHOLD_M}}
    )
    _, _, image = rendered(
        test_robot, config.camera, with_obstacle=False, object_centre_y_m=0.82
    )  # 9 cm beyond the tool
    result = run(test_robot, config, image.depth, 5)
    object_px = image.kind == KIND_OBJECT
    assert object_px.sum() > 100
    assert (result.labels[object_px] == LABEL_OBJECT).mean() > 0.9
    assert result.arms["left"].distance is None


def test_previous_method_takes_a_near_obstacle_for_the_robot(test_robot):
    """Fig. 14-15: an obstacle inside the fixed neighbourhood is labelled robot; the guard method on
    the same frame, with the test robot's d_TH (Remark 5's rule on its 4 cm capsules), keeps it an
    obstacle."""
    previous = config_from_dict({"method": {"name": "previous", "previous_radius_m": 0.2}})
    _, _, image = rendered(test_robot, previous.camera, gap_m=0.06, with_object=False)
    obstacle_px = image.kind == KIND_OBSTACLE
    r_prev = run(test_robot, previous, image.depth, 3)
    assert (r_prev.labels[obstacle_px] == LABEL_ROBOT).mean() > 0.5
    guard = config_from_dict({"self_identification": {"robot_threshold_m": TEST_ROBOT_THRESHOLD_M}})
    r_prop = run(test_robot, guard, image.depth, 3)
    assert (r_prop.labels[obstacle_px] == LABEL_OBSTACLE).mean() > 0.9


def test_pcl_primitive_roi_is_eq6_with_the_nearest_interpolation_point(test_robot):
    """The benchmark's baseline ROI (k-d tree radius search around every x_k) is the paper's eq. 6,
    d(p) = min_k |p - x_k|: count it independently. (Its pcl::Kmeans segmentation is not asserted:
    started from PCL's round-robin partition it leaves superpixels empty, see bench.json.)"""
    config = GuardConfig()
    config.method.stages = "pcl_primitives"
    _, skeleton, image = rendered(test_robot, config.camera)
    result = run(test_robot, config, image.depth, 1)
    v, u = np.nonzero(image.depth > 0)
    z = image.depth[v, u] * 1e-3
    p = np.column_stack([(u - 319.5) * z / 525, (v - 239.5) * z / 525, z])
    d = np.min([np.linalg.norm(p - x, axis=1) for x in skeleton.points_camera], axis=0)
    assert abs(result.roi_points - int((d < 0.4).sum())) <= 3  # float32 vs float64 at the boundary
    assert result.roi_points > 5000


@pytest.mark.parametrize("method", ["guard", "previous"])
def test_the_pair_names_the_movable_link_nearest_the_robot_point(fine_robot, fine_config, method):
    """`segment` of an arm's pair is the arm's movable skeleton segment nearest p_robot (by an
    independent projection on every segment), and arm_obstacle gives the pair in the base frame
    attached to that segment's link."""
    from baxter_guard.camera import invert_transform
    from baxter_guard.control.arms import arm_obstacle
    from baxter_guard.evaluation.methods import method_config

    config = method_config(fine_config, method)
    scene, skeleton, image = rendered(fine_robot, config.camera, gap_m=0.10)
    left = run(fine_robot, config, image.depth, 30).arms["left"]
    assert left.distance is not None
    movable = np.flatnonzero((skeleton.segment_arm == 1) & skeleton.segment_movable)
    a, b = skeleton.segment_start_camera[movable], skeleton.segment_end_camera[movable]
    t = np.clip(np.einsum("sj,sj->s", left.p_robot_camera - a, b - a) / np.einsum("sj,sj->s", b - a, b - a), 0, 1)
    gaps = np.linalg.norm(left.p_robot_camera - (a + t[:, None] * (b - a)), axis=1)
    assert left.segment == movable[np.argmin(gaps)]
    result = run(fine_robot, config, image.depth, 30)
    T_base_camera = invert_transform(T_CAMERA_BASE)
    obstacle = arm_obstacle(fine_robot, result, "left", T_base_camera)
    p = result.arms["left"].p_obstacle_camera
    assert obstacle.p_obstacle_base == pytest.approx(T_base_camera[:3, :3] @ p + T_base_camera[:3, 3])
    assert obstacle.link == fine_robot.skeleton.segment_start_frames[result.arms["left"].segment]
    assert arm_obstacle(fine_robot, result, "right", T_base_camera) is None
