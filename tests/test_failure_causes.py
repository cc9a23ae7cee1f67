"""The paper's method loses obstacles for four reasons; each has a scene built for it here, and the
guard method is checked against the exact truth on it (the paper's method on the same frames shows
the failure):

1. eq. 12 tests the superpixel mean against the link axis: a hand whose superpixel also holds its
   forearm has its mean far behind the palm;
2. a hand touching the arm joins a robot superpixel and, by eq. 9, becomes robot;
3. spheres the camera never saw keep radius 0: an obstacle above a hidden link is reported too far;
4. a calibration error between the recorded and the true camera pose;
5. (the guard's own, before its envelopes learned only while they move) a hand resting beside a
   still arm, within the noise margin of its envelope, was absorbed into it.

The scenes are analytic: the test robot as capsules, exact ray casting, exact distances. (The
simulator's scenes of the same kinds, on the real Baxter meshes with Kinect noise, are scored by
`baxter-guard evaluate`.)"""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.config import GuardConfig
from baxter_guard.evaluation.methods import method_config
from baxter_guard.evaluation.quality import detection_correct
from baxter_guard.guard import Guard
from baxter_guard.result import LABEL_OBSTACLE, LABEL_ROBOT
from baxter_guard.testing.analytic import (
    KIND_OBSTACLE,
    AnalyticScene,
    Box,
    Plane,
    Sphere,
    render,
    robot_capsules,
    true_arm_distance,
    visible_points,
)
from scenes import CAPSULE_RADIUS, T_CAMERA_BASE, joints, to_camera

# Baxter's d_TH (0.12 m: its thickest links) on the test robot's 4 cm capsules: as on Baxter's thin
# links, a hand within d_TH of the skeleton is near the link's surface.
CONFIG = GuardConfig()
D_OBS = CONFIG.obstacles.obstacle_radius_m
LEARNING_FRAMES = 20  # the robot alone first: the sphere model learns (guard: learned after 10 updates)


def wall() -> Plane:
    return Plane(to_camera([-1.0, 0, 0]), T_CAMERA_BASE[:3, :3] @ np.array([1.0, 0, 0]))


def run(robot, method: str, depths: list[np.ndarray]):
    guard = Guard(method_config(CONFIG, method), robot, T_camera_base=T_CAMERA_BASE)
    q = joints(robot)
    for i, depth in enumerate(depths):
        result = guard.step(depth, q, i / 30)
    return result


def frames(robot, obstacles: list[Sphere], objects: list[Box] = ()):
    """(scene with the obstacles, its rendering, LEARNING_FRAMES robot-only frames + 5 with them)."""
    capsules = robot_capsules(robot.skeleton.compute(joints(robot), T_CAMERA_BASE), CAPSULE_RADIUS)
    empty = render(AnalyticScene(capsules, [], list(objects), wall()), CONFIG.camera)
    scene = AnalyticScene(capsules, obstacles, list(objects), wall())
    image = render(scene, CONFIG.camera)
    return scene, image, [empty.depth] * LEARNING_FRAMES + [image.depth] * 5


def noise_margin_m(z_m: float) -> float:
    """m(z): the margin by which a measured surface point may lie beyond the true surface."""
    noise = CONFIG.sensor_noise
    sigma_z_m = noise.sigma_a_m + noise.sigma_b_per_m * (z_m - 0.4) ** 2
    return max(noise.margin_min_m, noise.margin_sigmas * sigma_z_m)


def true_left(scene, image) -> float:
    return true_arm_distance(scene, 1, visible_points(image, CONFIG.camera, KIND_OBSTACLE))[0]


def test_an_obstacle_is_found_by_its_nearest_points_not_its_superpixel_mean(test_robot):
    """A palm 17 cm above the left upper arm and its forearm going up, then bending along the arm
    35 cm above it: its superpixel's mean lies beyond d_obs of the axis, its nearest points do not."""
    palm = np.array([0.0, 0.35, 0.8 + CAPSULE_RADIUS + 0.17 + 0.045])
    centres = [palm] + [palm + [0, 0, 0.05 * i] for i in range(1, 4)]
    centres += [centres[-1] + [0, -0.05 * i, 0] for i in range(1, 7)]
    hand = [Sphere(to_camera(c), 0.045 if i == 0 else 0.035) for i, c in enumerate(centres)]
    scene, image, depths = frames(test_robot, hand)
    truth = true_left(scene, image)
    assert truth == pytest.approx(0.17, abs=0.005)
    assert run(test_robot, "paper", depths).arms["left"].distance is None  # eq. 12 misses it
    guard = run(test_robot, "guard", depths).arms["left"]
    assert guard.distance is not None and detection_correct(guard.distance, truth, D_OBS)
    assert abs(guard.distance - truth) < 0.005


@pytest.mark.parametrize("gap_m", [0.0, 0.01, 0.02])
def test_a_hand_touching_the_arm_is_split_from_it(test_robot, gap_m):
    """A hand-sized sphere `gap_m` from the left upper arm joins a robot superpixel (eq. 9); the
    guard releases its points that lie outside the learned envelope by more than the noise margin
    (~1.8 cm at 2 m). Its distance is then never below the truth and at most a few noise margins
    above it: below d_c, where the avoidance law already moves at full speed."""
    hand = Sphere(to_camera([0.0, 0.35, 0.8 + CAPSULE_RADIUS + gap_m + 0.05]), 0.05)
    scene, image, depths = frames(test_robot, [hand])
    truth = true_left(scene, image)
    paper = run(test_robot, "paper", depths)
    assert paper.arms["left"].distance is None
    assert (paper.labels[image.kind == KIND_OBSTACLE] == LABEL_ROBOT).mean() > 0.5  # taken for the robot
    guard = run(test_robot, "guard", depths)
    hand_px = (image.kind == KIND_OBSTACLE) & (image.depth > 0)
    assert (guard.labels[hand_px] == LABEL_OBSTACLE).mean() > 0.5
    z_m = float(np.median(image.z_m[hand_px]))
    margin_m = noise_margin_m(z_m)
    d = guard.arms["left"].distance
    assert d is not None and truth - 0.005 <= d <= truth + 2.5 * margin_m
    assert d < CONFIG.avoidance.critical_distance_m


def test_an_obstacle_above_a_link_the_camera_never_saw_is_measured_at_its_surface(test_robot):
    """A box near the camera hides the outer part of the left upper arm from the first frame on; a
    hand 10 cm above that part stays in view above the box. The paper's hidden spheres keep radius 0
    (the distance is to the axis, a capsule radius too far); the guard gives them the radius seen
    on the rest of the segment."""
    # The camera is at base (2, 0, 0.6); a box at x = 1.2 covers the rays to the arm's outer part.
    R = T_CAMERA_BASE[:3, :3]
    occluder = Box(to_camera([1.2, 0.165, 0.676]), R, np.array([0.02, 0.045, 0.022]))
    hand = Sphere(to_camera([0.0, 0.42, 0.8 + CAPSULE_RADIUS + 0.10 + 0.05]), 0.05)
    scene, image, depths = frames(test_robot, [hand], [occluder])
    truth = true_left(scene, image)
    assert truth == pytest.approx(0.10, abs=0.01)
    paper = run(test_robot, "paper", depths)
    skeleton = test_robot.skeleton.compute(joints(test_robot), T_CAMERA_BASE)
    left = (skeleton.segment_arm[skeleton.point_segment] == 1) & skeleton.segment_movable[skeleton.point_segment]
    hidden = left & (paper.sphere_counts == 0)
    assert hidden.sum() >= 3 and (paper.sphere_radii[hidden] == 0.0).all()  # never seen: radius 0
    assert not detection_correct(paper.arms["left"].distance, truth, D_OBS)
    guard = run(test_robot, "guard", depths)
    np.testing.assert_allclose(guard.sphere_radii[hidden], CAPSULE_RADIUS, atol=0.01)  # the segment's radius
    assert detection_correct(guard.arms["left"].distance, truth, D_OBS)
    without_prior = run(test_robot, "guard-no-occlusion-prior", depths)  # the ablation row
    assert not detection_correct(without_prior.arms["left"].distance, truth, D_OBS)


RESTING_FRAMES = 150  # 5 s


@pytest.mark.parametrize("gap_m", [0.0, 0.01, 0.02])
def test_a_hand_resting_beside_a_still_arm_is_not_absorbed(test_robot, gap_m):
    """A hand-sized sphere `gap_m` from the still left upper arm for 5 s. Its points within the noise
    margin of the learned envelope stay robot; updated every frame (the ablation row), the envelope
    grows by a tenth of what it took in each frame until the whole hand is robot and no obstacle is
    left (within 2 s). Updated only while the sphere moves, it does not: every frame reports the hand at
    most 1 cm nearer than the truth and at most 2.5 noise margins farther."""
    hand = Sphere(to_camera([0.0, 0.35, 0.8 + CAPSULE_RADIUS + gap_m + 0.05]), 0.05)
    scene, image, depths = frames(test_robot, [hand])
    depths = depths[:LEARNING_FRAMES] + depths[-1:] * RESTING_FRAMES
    truth = true_left(scene, image)
    hand_px = (image.kind == KIND_OBSTACLE) & (image.depth > 0)
    z_m = float(np.median(image.z_m[hand_px]))
    margin_m = noise_margin_m(z_m)
    reported = {}
    for method in ("guard", "guard-envelope-every-frame"):
        guard = Guard(method_config(CONFIG, method), test_robot, T_camera_base=T_CAMERA_BASE)
        reported[method] = [
            guard.step(depth, joints(test_robot), i / 30).arms["left"].distance for i, depth in enumerate(depths)
        ]
    resting = reported["guard"][LEARNING_FRAMES:]
    assert all(d is not None and truth - 0.01 <= d <= truth + 2.5 * margin_m for d in resting), (truth, resting)
    assert reported["guard-envelope-every-frame"][-1] is None  # absorbed


def rotated(T: np.ndarray, angle_deg: float, axis, offset_m) -> np.ndarray:
    """T_camera_base with a rotation of `angle_deg` about `axis` and a translation `offset_m`
    (camera frame) put in front of it: what a calibration off by that much records."""
    a, k = np.radians(angle_deg), np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    E = np.eye(4)
    E[:3, :3] = np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K
    E[:3, 3] = offset_m
    return E @ T


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1)])
@pytest.mark.parametrize("gap_m", [0.05, 0.10])
def test_a_calibration_error_still_finds_the_obstacle(test_robot, axis, gap_m):
    """The recorded T_camera_base is 2 cm and 1.5 deg off the true one (the skeleton misses the arm
    by up to ~7 cm at 2 m): the guard's sphere centres move across the links to the outlines the camera
    sees, and the hand `gap_m` above the arm is reported within 1 cm. With the centres on the skeleton
    (the ablation row) the spheres grow to reach the arm and stand out of it towards the hand: the tilt
    about the camera's x axis errs by 2-2.5 cm; the paper's method loses it or errs by more than 2 cm."""
    hand = Sphere(to_camera([0.0, 0.35, 0.8 + CAPSULE_RADIUS + gap_m + 0.05]), 0.05)
    scene, image, depths = frames(test_robot, [hand])
    truth = true_left(scene, image)
    recorded = rotated(T_CAMERA_BASE, 1.5, axis, 0.02 * np.roll(np.asarray(axis, float), 1))
    reported = {}
    for method in ("guard", "guard-fixed-centres", "paper"):
        guard = Guard(method_config(CONFIG, method), test_robot, T_camera_base=recorded)
        for i, depth in enumerate(depths):
            result = guard.step(depth, joints(test_robot), i / 30)
        reported[method] = result.arms["left"].distance
    assert reported["guard"] is not None and abs(reported["guard"] - truth) <= 0.01
    if axis == (1, 0, 0):
        assert abs(reported["guard-fixed-centres"] - truth) > 0.02
        assert reported["paper"] is None or abs(reported["paper"] - truth) > 0.02


def test_a_hand_near_the_gripper_is_an_obstacle_not_the_object(test_robot):
    """Eq. 11 takes any superpixel whose mean is within d_pd = 0.3 m of an end-effector for the object
    to operate: a hand 8 cm beyond the left tool's tip is never reported. The guard method keeps as
    the object only what touches the gripper."""
    hand = Sphere(to_camera([0.0, 0.7 + CAPSULE_RADIUS + 0.08 + 0.05, 0.8]), 0.05)
    scene, image, depths = frames(test_robot, [hand])
    truth = true_left(scene, image)
    assert truth == pytest.approx(0.08, abs=0.005)
    assert run(test_robot, "paper", depths).arms["left"].distance is None
    assert run(test_robot, "guard-eq11-object", depths).arms["left"].distance is None  # the ablation row
    guard = run(test_robot, "guard", depths).arms["left"]
    assert detection_correct(guard.distance, truth, D_OBS)
