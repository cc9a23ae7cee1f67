"""The C++ core against the numpy reference (docs/pipeline.md) on the same frames: the reference's
skeleton is its own (forward kinematics read from the URDF, not KDL), and whole frames agree
exactly in their labels and to 1e-6 in every number, over seeded random joint vectors of Baxter
and of the test robot, with an obstacle beside each arm and noisy depth.

The core computes in float32 where the reference computes in float64 (points, point distances),
so a point within float32 rounding of a tie (two superpixel means, two x_k, d(p) at a threshold)
could part them; at the default configuration none did in 430 noisy frames of these scenes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from baxter_guard.camera import default_T_camera_base, project
from baxter_guard.config import CameraConfig, SensorNoiseConfig, config_from_dict
from baxter_guard.evaluation.methods import METHODS as ALL_METHODS
from baxter_guard.guard import Guard
from baxter_guard.result import ARMS
from baxter_guard.testing.analytic import KIND_OBSTACLE, AnalyticScene, Plane, Sphere, render, robot_capsules
from baxter_guard.testing.reference import ReferencePipeline, ReferenceSkeleton, distance_to_segments
from scenes import T_CAMERA_BASE, TEST_ROBOT_THRESHOLD_M, joints

TOL = 1e-6
CAMERA = CameraConfig(width=320, height=240, fx=262.5, fy=262.5, cx=159.5, cy=119.5)  # a Kinect at half size
Q_COUNT = 8
OBSTACLE_RADIUS_M = 0.08
GAPS_M = (0.12, 0.10)  # obstacle surface to capsule surface, frame 1 and frame 2 of each q
MIN_OBSTACLE_PIXELS = 60
ARM_CODES = {"left": 1, "right": 2}


@dataclass(frozen=True)
class RobotSetup:
    fixture: str
    capsule_radius_m: float
    T_camera_base: np.ndarray
    config: dict
    wall: bool  # a wall 1 m behind the base (beyond r_ROI: the ROI must leave it out)


SETUPS = {
    "test_dual_arm": RobotSetup(
        "test_robot",
        0.04,
        T_CAMERA_BASE,
        {"self_identification": {"robot_threshold_m": TEST_ROBOT_THRESHOLD_M}},
        wall=True,
    ),
    "baxter": RobotSetup(
        "baxter", 0.06, default_T_camera_base(), {}, wall=False
    ),  # (the reference's time is in its ROI)
}
# The methods the reference implements, with their configuration changes from the method list.
METHODS = {name: ALL_METHODS[name][1] for name in ("paper-quantile", "paper", "previous")}


def random_joints(robot, n: int, seed: int) -> np.ndarray:
    """Joint vectors uniform within the limits (a continuous joint within ±π)."""
    lo, hi = robot.kinematics.joint_lower, robot.kinematics.joint_upper
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, len(lo)))


def obstacle_beside(skeleton, arm: str, offset_m: float) -> np.ndarray | None:
    """The centre of an obstacle `offset_m` sideways (perpendicular to the link and to the line of
    sight) from an interpolation point of the arm's movable links: in view, with no skeleton
    segment nearer than `offset_m`, and farther than d_pd + its radius from both end-effectors (so
    that eq. 11 does not take it for the object). The middle one of those; None if there is none."""
    k = np.flatnonzero((skeleton.point_arm == ARM_CODES[arm]) & skeleton.point_movable)
    x, s = skeleton.points_camera[k], skeleton.point_segment[k]
    side = np.cross(skeleton.segment_end_camera[s] - skeleton.segment_start_camera[s], x)
    centres = x + offset_m * side / np.linalg.norm(side, axis=1)[:, None]
    ee = skeleton.end_effectors_camera
    far_from_ee = np.linalg.norm(centres[:, None] - ee[None], axis=2).min(axis=1) > 0.3 + OBSTACLE_RADIUS_M + 0.02
    alone = (
        distance_to_segments(centres, skeleton.segment_start_camera, skeleton.segment_end_camera)[0] > offset_m - 1e-9
    )
    uv = project(centres, CAMERA)
    in_view = (
        (centres[:, 2] > 0.8)
        & (uv[:, 0] > 20)
        & (uv[:, 0] < CAMERA.width - 20)
        & (uv[:, 1] > 20)
        & (uv[:, 1] < CAMERA.height - 20)
    )
    ok = np.flatnonzero(far_from_ee & alone & in_view)
    return centres[ok[len(ok) // 2]] if len(ok) else None


def arm_scene(robot, setup: RobotSetup, q: np.ndarray, gap_m: float) -> AnalyticScene | None:
    """The robot's capsules at q, an obstacle sphere beside each arm (and the wall)."""
    skeleton = robot.skeleton.compute(q, setup.T_camera_base)
    centres = [obstacle_beside(skeleton, arm, setup.capsule_radius_m + gap_m + OBSTACLE_RADIUS_M) for arm in ARMS]
    if any(c is None for c in centres):
        return None
    R, t = setup.T_camera_base[:3, :3], setup.T_camera_base[:3, 3]
    wall = Plane(R @ [-1.0, 0.0, 0.0] + t, R @ np.array([1.0, 0.0, 0.0])) if setup.wall else None
    return AnalyticScene(
        robot_capsules(skeleton, setup.capsule_radius_m), [Sphere(c, OBSTACLE_RADIUS_M) for c in centres], [], wall
    )


def noisy_depth(image, rng: np.random.Generator) -> np.ndarray:
    """The exact depth with the Kinect v1's axial noise sigma_z(z) = a + b (z - 0.4)^2, rounded to
    millimetres, and 3 % of the readings dropped."""
    noise = SensorNoiseConfig()
    z = np.nan_to_num(image.z_m, nan=0.0)
    sigma = noise.sigma_a_m + noise.sigma_b_per_m * (z - 0.4) ** 2
    depth = np.rint((z + rng.standard_normal(z.shape) * sigma) / 0.001)
    depth[(image.depth == 0) | (rng.random(z.shape) < 0.03)] = 0
    return depth.astype(np.uint16)


def frames_for(robot, setup: RobotSetup, seed: int) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Q_COUNT random joint vectors (drawn in order, keeping those where both obstacles fit and show
    at least MIN_OBSTACLE_PIXELS), each with one noisy frame per gap: [[(q, depth), ...], ...]."""
    rng = np.random.default_rng(seed)
    chosen = []
    for q in random_joints(robot, 400, seed):
        scenes = [arm_scene(robot, setup, q, gap) for gap in GAPS_M]
        if any(s is None for s in scenes):
            continue
        images = [render(s, CAMERA) for s in scenes]
        if all(
            ((im.kind == KIND_OBSTACLE) & (im.primitive == i) & (im.depth > 0)).sum() >= MIN_OBSTACLE_PIXELS
            for im in images
            for i in range(len(ARMS))
        ):
            chosen.append([(q, noisy_depth(im, rng)) for im in images])
        if len(chosen) == Q_COUNT:
            return chosen
    raise AssertionError(f"only {len(chosen)} joint vectors of {robot.name} fit both obstacles")


@pytest.fixture(scope="module")
def robot_frames(request):
    cache = {}

    def get(name: str):
        if name not in cache:
            setup = SETUPS[name]
            robot = request.getfixturevalue(setup.fixture)
            cache[name] = robot, setup, frames_for(robot, setup, seed=12)
        return cache[name]

    return get


# --- stage 1 ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SETUPS))
def test_reference_skeleton_equals_the_core_skeleton(request, name):
    setup = SETUPS[name]
    robot = request.getfixturevalue(setup.fixture)
    reference = ReferencePipeline(config_from_dict({"method": {"name": "proposed"}}), robot, setup.T_camera_base)
    assert isinstance(reference.skeleton, ReferenceSkeleton)  # its own forward kinematics, not robot.skeleton
    for q in random_joints(robot, 50, seed=3):
        core, own = robot.skeleton.compute(q, setup.T_camera_base), reference.skeleton.compute(q, setup.T_camera_base)
        assert own.segment_names == core.segment_names
        np.testing.assert_array_equal(own.segment_arm, core.segment_arm)
        np.testing.assert_array_equal(own.segment_movable, core.segment_movable)
        np.testing.assert_array_equal(own.point_segment, core.point_segment)
        for field in ("segment_start_camera", "segment_end_camera", "points_camera", "end_effectors_camera"):
            np.testing.assert_allclose(getattr(own, field), getattr(core, field), rtol=0, atol=1e-12, err_msg=field)


def test_reference_forward_kinematics_by_hand(test_robot):
    """The test robot's arms: mount at base (0, ±0.2, 0.5), 0.3 up to j2, then 0.3 and the tool's
    0.2 along the link's x. The left arm yawed by 90° reaches along base +y, the right one along +x;
    the right j2 at 90° (about y) turns its link down."""
    skeleton = ReferenceSkeleton(test_robot.urdf_path, test_robot.skeleton.spec, 0.05, test_robot.joint_names)
    q = joints(test_robot)
    frame = skeleton.compute(q, np.eye(4))
    np.testing.assert_allclose(frame.end_effectors_camera[0], [0.0, 0.7, 0.8], atol=1e-12)
    np.testing.assert_allclose(frame.end_effectors_camera[1], [0.5, -0.2, 0.8], atol=1e-12)
    q[test_robot.joint_names.index("right_j2")] = np.pi / 2
    np.testing.assert_allclose(skeleton.compute(q, np.eye(4)).end_effectors_camera[1], [0.0, -0.2, 0.3], atol=1e-12)


# --- whole frames -------------------------------------------------------------------------------


def assert_same_frame(a, b, where: str) -> None:
    assert (a.valid_points, a.roi_points, a.robot_points) == (b.valid_points, b.roi_points, b.robot_points), where
    np.testing.assert_array_equal(a.labels, b.labels, err_msg=where)
    np.testing.assert_allclose(a.sphere_centres_camera, b.sphere_centres_camera, rtol=0, atol=1e-12, err_msg=where)
    np.testing.assert_allclose(a.sphere_radii, b.sphere_radii, rtol=0, atol=TOL, err_msg=where)
    np.testing.assert_array_equal(a.sphere_counts, b.sphere_counts, err_msg=where)
    np.testing.assert_array_equal(a.superpixel_sizes, b.superpixel_sizes, err_msg=where)
    np.testing.assert_array_equal(a.superpixel_labels, b.superpixel_labels, err_msg=where)
    np.testing.assert_array_equal(a.superpixel_obstacle_arms, b.superpixel_obstacle_arms, err_msg=where)
    np.testing.assert_allclose(a.superpixel_means_camera, b.superpixel_means_camera, rtol=0, atol=TOL, err_msg=where)
    for arm in ARMS:
        ca, cb = a.arms[arm], b.arms[arm]
        assert (ca.distance is None) == (cb.distance is None), (where, arm)
        assert ca.obstacle_points == cb.obstacle_points and ca.sphere == cb.sphere, (where, arm)
        if cb.distance is None:
            continue
        assert abs(ca.distance - cb.distance) <= TOL and abs(ca.distance_raw - cb.distance_raw) <= TOL, (where, arm)
        for field in ("p_robot_camera", "p_obstacle_camera", "p_robot_raw_camera", "p_obstacle_raw_camera"):
            np.testing.assert_allclose(
                getattr(ca, field), getattr(cb, field), rtol=0, atol=TOL, err_msg=f"{where} {arm} {field}"
            )


@pytest.mark.parametrize(
    "name, method",
    [("test_dual_arm", m) for m in sorted(METHODS)] + [("baxter", "paper-quantile"), ("baxter", "previous")],
)  # (the max radius differs in one rank)
def test_core_equals_reference_over_random_joints(robot_frames, name, method):
    robot, setup, frames = robot_frames(name)
    config = config_from_dict({"camera": CAMERA.model_dump(), **setup.config, **METHODS[method]})
    core = Guard(config, robot, T_camera_base=setup.T_camera_base)
    reference = ReferencePipeline(config, robot, setup.T_camera_base)
    compared = {arm: 0 for arm in ARMS}
    t = 0.0
    for i, sequence in enumerate(frames):
        core.reset()
        reference.reset()
        for j, (q, depth) in enumerate(sequence):  # the second frame starts from the first's means, radii, filters
            a, b = core.step(depth, q, t), reference.step(depth, q, t)
            t += 1 / 30
            assert_same_frame(a, b, f"{name} {method} q#{i} frame {j}")
            for arm in ARMS:
                compared[arm] += b.arms[arm].distance is not None
    n = sum(len(s) for s in frames)
    # each arm's collision branch (obstacle points, eq. 13's filter, the sphere or segment model) is compared
    assert all(4 * count >= 3 * n for count in compared.values()), compared
