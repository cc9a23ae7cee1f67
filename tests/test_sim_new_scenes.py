"""The simulator's scenes beyond a single hand: gaps and paths exact against the meshes (checked by
brute force, independently of coal), obstacles in view near their nearest approach, true
distances against brute force under another camera, the calibration error, and the seeds that
place every scene."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from baxter_guard.camera import invert_transform
from baxter_guard.config import GuardConfig
from baxter_guard.io.recording import Recording
from baxter_guard.result import LABEL_OBJECT, LABEL_OBSTACLE, LABEL_ROBOT
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.paths import ApproachPath
from baxter_guard.sim.props import PALM_RADIUS_M
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.scenes import build_scene, passing_path
from baxter_guard.sim.simulate import SCENE_FILE, simulate
from baxter_guard.sim.truth import frame_truth
from baxter_guard.sim.world import LEFT, RIGHT, World
from triangle_distance import point_mesh_distance

NEW_SCENES = [
    "two_hands",
    "thin_pole",
    "thrown_ball",
    "box_carried_past",
    "arm_toward_obstacle",
    "hand_near_held_object",
    "camera_beside",
    "calibration_error",
]
SEEDED_SCENES = [
    "hand_approach_forearm",
    "hand_near_elbow",
    "hand_passing",
    "sleeve_left_arm",
    "box_in_gripper_hand_left",
    "arm_moving_obstacle_static",
    "hand_occluding",
] + NEW_SCENES
ROI_M = 0.4  # the region of interest around the arm skeleton


@pytest.fixture(scope="module")
def world(baxter) -> World:
    return World.create(baxter)


@pytest.fixture(scope="module")
def scenes(world):
    return {name: build_scene(name, world) for name in NEW_SCENES}


def arm_mesh(world: World, q: np.ndarray, arm: int) -> trimesh.Trimesh:
    return trimesh.util.concatenate(
        [b.mesh_base for b in world.meshes.bodies(q) if b.kind == LABEL_ROBOT and b.arm == arm]
    )


def brute_distance(points_base: np.ndarray, mesh: trimesh.Trimesh, candidates: int = 20) -> float:
    """Least distance of the points to the mesh by brute force over all its triangles, for the
    points nearest the mesh's vertices."""
    near_vertex, _ = cKDTree(mesh.vertices).query(points_base)
    chosen = np.asarray(points_base)[np.argsort(near_vertex)[:candidates]]
    return min(point_mesh_distance(p, mesh.vertices, mesh.faces)[0] for p in chosen)


def box_gap(mesh: trimesh.Trimesh, T_base_box: np.ndarray, extents_m) -> float:
    """Gap between a mesh and a box, by brute force: its vertices to the box (closed form) and
    the box's edges (1 mm samples) to its triangles."""
    half = 0.5 * np.asarray(extents_m)
    local = (mesh.vertices - T_base_box[:3, 3]) @ T_base_box[:3, :3]
    vertex_gap = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=1).min()
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    edges = [(a, b) for i, a in enumerate(corners) for b in corners[i + 1 :] if np.count_nonzero(a != b) == 1]
    samples = np.vstack(
        [a + np.linspace(0, 1, int(np.linalg.norm(b - a) / 1e-3) + 1)[:, None] * (b - a) for a, b in edges]
    )
    samples_base = samples @ T_base_box[:3, :3].T + T_base_box[:3, 3]
    return min(vertex_gap, brute_distance(samples_base, mesh))


def prop(state, name: str):
    return next(b for b in state.props if b.name == name)


def ideal_frame(world: World, scene, phase: float):
    state = scene.state(phase)
    bodies = world.meshes.bodies(state.q) + state.props
    depth, hits = KinectModel.ideal().render(
        PreparedScene(bodies, scene.T_camera_base_true), GuardConfig().camera, np.random.default_rng(0)
    )
    labels, arms = frame_truth(world.surfaces, hits, bodies, depth, scene.T_camera_base_true)
    return state, bodies, hits, labels, arms


def test_two_hands_stop_at_their_gaps(scenes, world):
    scene = scenes["two_hands"]
    start, end = scene.state(0.0), scene.state(1.0)
    assert scene.gaps_m == {LEFT: 0.05, RIGHT: 0.09}
    for arm, side in ((LEFT, "left"), (RIGHT, "right")):
        mesh = arm_mesh(world, end.q, arm)
        palm_end = prop(end, f"{side}_hand_palm").T_base_body[:3, 3]
        assert point_mesh_distance(palm_end, mesh.vertices, mesh.faces)[0] - PALM_RADIUS_M == pytest.approx(
            scene.gaps_m[arm], abs=1e-5
        )
        assert (
            world.palm_gap(prop(start, f"{side}_hand_palm").T_base_body[:3, 3], arm, start.q) > scene.gaps_m[arm] + 0.25
        )
        assert world.palm_gap(palm_end, RIGHT if arm == LEFT else LEFT, end.q) > 0.5  # each hand at its own arm


def test_thin_pole_stops_at_its_gap(scenes, world):
    scene = scenes["thin_pole"]
    pole = prop(scene.state(1.0), "pole")
    assert pole.kind == LABEL_OBSTACLE
    radius, half_length = 0.01, 0.6
    assert pole.mesh.extents == pytest.approx([2 * half_length, 2 * radius, 2 * radius], abs=1e-9)
    centre, axis = pole.T_base_body[:3, 3], pole.T_base_body[:3, 0]
    mesh = arm_mesh(world, scene.q_ready, LEFT)
    # Vertices to the cylinder (closed form), and the axis (0.5 mm samples) to the triangles.
    along = np.clip((mesh.vertices - centre) @ axis, -half_length, half_length)
    vertex_gap = np.linalg.norm(mesh.vertices - centre - along[:, None] * axis, axis=1).min() - radius
    axis_points = centre + np.linspace(-half_length, half_length, 2401)[:, None] * axis
    brute = min(vertex_gap, brute_distance(axis_points, mesh) - radius)
    assert brute == pytest.approx(scene.gap_m, abs=3e-4)  # the 48-sided pole is at most 0.02 mm inside the cylinder
    start = prop(scene.state(0.0), "pole")
    assert world.prop_gap([start], LEFT, scene.q_ready) > scene.gap_m + 0.3


def test_thrown_ball_flies_at_4_mps_and_passes_at_5_cm(scenes, world):
    scene = scenes["thrown_ball"]
    n = scene.default_frames
    phases = np.arange(n) / (n - 1)
    mesh = arm_mesh(world, scene.q_ready, LEFT)
    nearest = scene.state(phases[scene.nearest_frame])
    centre = prop(nearest, "ball").T_base_body[:3, 3]
    assert point_mesh_distance(centre, mesh.vertices, mesh.faces)[0] - 0.035 == pytest.approx(0.05, abs=1e-5)

    def speed(t: float) -> float:
        return np.linalg.norm(scene.path.centre_base(t + 1e-6) - scene.path.centre_base(t - 1e-6)) / 2e-6

    assert speed(0.0) == pytest.approx(4.0, abs=1e-6)  # at the pass point the flight is scripted from
    assert speed(scene.nearest_frame / 30 - scene.pass_time_s) == pytest.approx(4.0, rel=0.01)  # and at the nearest
    gaps = {}
    for i, phase in enumerate(phases):
        balls = [b for b in scene.state(phase).props if b.name == "ball"]
        if balls:
            gaps[i] = world.sphere_gap(balls[0].T_base_body[:3, 3], 0.035, LEFT, scene.q_ready)
    assert min(gaps) > 60  # the sphere model has 60 frames without the ball
    assert min(gaps.values()) == pytest.approx(0.05, abs=1e-6) and gaps[scene.nearest_frame] == min(gaps.values())
    assert 2 <= sum(g < 0.3 for g in gaps.values()) <= 6  # fast: a few frames within d_obs


def test_box_carried_past_comes_to_10_cm(scenes, world):
    scene = scenes["box_carried_past"]
    box = prop(scene.state(0.5), "carried_box")
    assert box.kind == LABEL_OBSTACLE and sorted(box.mesh.extents) == pytest.approx([0.3, 0.3, 0.4])

    def gap(s: float) -> float:
        body = scene.box_body(scene.path.palm_base(s))
        return min(world.prop_gap([body], arm, scene.q_ready) for arm in (LEFT, RIGHT))

    nearest = min(
        (minimize_scalar(gap, bounds=b, method="bounded", options={"xatol": 1e-5}) for b in ((0, 0.5), (0.5, 1))),
        key=lambda r: r.fun,
    )
    assert nearest.fun == pytest.approx(0.10, abs=1e-5)
    assert min(gap(s) for s in np.linspace(0, 1, 21)) >= 0.10 - 1e-9
    T = scene.box_body(scene.path.palm_base(nearest.x)).T_base_body
    arm = LEFT if nearest.x < 0.5 else RIGHT
    assert box_gap(arm_mesh(world, scene.q_ready, arm), T, scene.extents_m) == pytest.approx(0.10, abs=2e-4)


def test_arm_toward_obstacle_stops_short_of_the_box(scenes, world):
    scene = scenes["arm_toward_obstacle"]
    start, end = scene.state(0.0), scene.state(1.0)
    box = prop(end, "held_box_obstacle")
    assert box.kind == LABEL_OBSTACLE and np.array_equal(box.T_base_body, prop(start, "held_box_obstacle").T_base_body)
    assert np.array_equal(start.q, scene.q_ready) and not np.array_equal(end.q, start.q)
    assert box_gap(arm_mesh(world, end.q, LEFT), box.T_base_body, scene.extents_m) == pytest.approx(0.04, abs=2e-4)
    gaps = [world.prop_gap([box], LEFT, scene.state(p).q) for p in np.linspace(0, 1, 11)]
    assert gaps[0] > 0.1 and all(a >= b - 1e-9 for a, b in zip(gaps, gaps[1:]))  # the arm only nears the box


def test_hand_comes_to_5_cm_of_the_held_can(scenes, world):
    scene = scenes["hand_near_held_object"]
    end = scene.state(1.0)
    can = prop(end, "held_can")
    assert can.kind == LABEL_OBJECT and can.arm != RIGHT
    palm = prop(end, "hand_palm")
    # The palm's centre to the can (a cylinder of radius 33 mm, length 120 mm along its own x after the pose).
    T_base_can = can.T_base_body
    centre_can = T_base_can[:3, :3] @ np.array([0.0, 0.0, 0.06]) + T_base_can[:3, 3]
    axis = T_base_can[:3, 0]
    p = palm.T_base_body[:3, 3] - centre_can
    axial, radial = abs(p @ axis) - 0.06, np.linalg.norm(p - (p @ axis) * axis) - 0.033
    to_can = np.hypot(max(axial, 0.0), max(radial, 0.0)) if max(axial, radial) > 0 else max(axial, radial)
    # The mesh gap of palm (icosphere) and can (48 sides) is a little over the ideal shapes'.
    assert to_can - PALM_RADIUS_M == pytest.approx(scene.gap_m, abs=1.5e-3)
    assert to_can - PALM_RADIUS_M <= scene.gap_m + 1e-9
    assert world.prop_gap([b for b in end.props if b.name.startswith("hand")], RIGHT, end.q) > 0.02


@pytest.mark.parametrize(
    "name, phase, arm, least_pixels",
    [
        ("two_hands", 1.0, RIGHT, 300),
        ("thin_pole", 1.0, LEFT, 300),
        ("thrown_ball", None, LEFT, 50),
        ("box_carried_past", None, LEFT, 3000),
        ("arm_toward_obstacle", 1.0, LEFT, 1000),
        ("hand_near_held_object", 1.0, RIGHT, 300),
        ("camera_beside", 1.0, LEFT, 300),
        ("calibration_error", 1.0, LEFT, 300),
    ],
)
def test_obstacle_in_view_at_the_nearest_approach(scenes, world, name, phase, arm, least_pixels):
    scene = scenes[name]
    if name == "thrown_ball":
        phase = scene.nearest_frame / (scene.default_frames - 1)
    if name == "box_carried_past":  # the box passes the left arm in the first half of its pass
        phase = min(
            np.linspace(0.25, 0.55, 13),
            key=lambda p: world.prop_gap([prop(scene.state(p), "carried_box")], LEFT, scene.q_ready),
        )
    frame = scene.render(scene.state(phase), GuardConfig().camera, KinectModel.ideal(), np.random.default_rng(0))
    assert np.count_nonzero(frame.truth_labels == LABEL_OBSTACLE) >= least_pixels
    truth = frame.truth_arms["left" if arm == LEFT else "right"]
    # The whole obstacle's gap to this arm: the true distance of its visible points is no less.
    whole = world.prop_gap([b for b in scene.state(phase).props if b.kind == LABEL_OBSTACLE], arm, scene.state(phase).q)
    assert whole - 1e-6 <= truth.distance <= ROI_M  # and within the region of interest round the arm
    if name != "hand_near_held_object":  # there the gap is scripted to the can
        assert whole == pytest.approx(scene.gaps_m[arm] if name == "two_hands" else scene.gap_m, abs=2e-3)


@pytest.mark.parametrize("name, arm", [("camera_beside", LEFT), ("two_hands", RIGHT)])
def test_true_distance_matches_brute_force(scenes, world, name, arm):
    scene = scenes[name]
    state, bodies, hits, labels, arms = ideal_frame(world, scene, 1.0)
    truth = arms["left" if arm == LEFT else "right"]
    mesh = arm_mesh(world, state.q, arm)
    R, t = scene.T_camera_base_true[:3, :3], scene.T_camera_base_true[:3, 3]
    obstacle = (hits.point_camera[labels == LABEL_OBSTACLE] - t) @ R
    assert truth.distance == pytest.approx(brute_distance(obstacle, mesh, candidates=25), abs=1e-6)
    assert point_mesh_distance(truth.p_robot_base, mesh.vertices, mesh.faces)[0] < 1e-6
    assert np.linalg.norm(truth.p_robot_base - truth.p_obstacle_base) == pytest.approx(truth.distance, abs=1e-6)


def test_camera_beside_is_90_degrees_round_at_the_same_distance(scenes, world):
    eye = invert_transform(scenes["camera_beside"].T_camera_base_true)[:3, 3]
    assert eye == pytest.approx([0.25, 2.25, 0.55], abs=1e-9)
    default_eye = world.camera_position_base
    look_at = np.array([0.25, 0.0, 0.15])
    assert np.linalg.norm(eye - look_at) == pytest.approx(np.linalg.norm(default_eye - look_at), abs=1e-9)
    assert scenes["camera_beside"].T_camera_base_recorded is scenes["camera_beside"].T_camera_base_true


@pytest.mark.parametrize("seed", [None, 3])
def test_calibration_error_is_2_cm_and_1_5_degrees(world, seed):
    scene = build_scene("calibration_error", world, None if seed is None else np.random.default_rng(seed))
    true, recorded = scene.T_camera_base_true, scene.T_camera_base_recorded
    assert np.array_equal(true, world.T_camera_base)
    eye_true, eye_recorded = invert_transform(true), invert_transform(recorded)
    assert np.linalg.norm(eye_recorded[:3, 3] - eye_true[:3, 3]) == pytest.approx(0.02, abs=1e-12)
    cos_angle = (np.trace(recorded[:3, :3] @ true[:3, :3].T) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cos_angle, -1, 1))) == pytest.approx(1.5, abs=1e-6)


def test_calibration_error_recording_has_the_recorded_pose_and_true_truth(tmp_path, world):
    out = simulate(world, "calibration_error", tmp_path / "rec", GuardConfig().camera, frames=1, seed=5)
    scene = build_scene("calibration_error", world, np.random.default_rng(5))
    recording = Recording.open(out)
    assert np.allclose(recording.meta.T_camera_base, scene.T_camera_base_recorded, atol=1e-12)
    described = json.loads((out / SCENE_FILE).read_text())
    assert described["scene"] == "calibration_error" and described["seed"] == 5
    assert described["parameters"] == scene.parameters()
    assert np.allclose(described["T_camera_base_true"], world.T_camera_base, atol=1e-12)
    # The truth comes from the true geometry: the hand at its end is scripted.gap_m from the forearm.
    frame = next(iter(recording))
    assert scene.gap_m - 1e-3 <= frame.truth_arms["left"]["distance"] <= scene.gap_m + 0.03


@pytest.mark.parametrize("name", SEEDED_SCENES)
def test_seeds_place_scenes_reproducibly_and_differently(world, name):
    def placed(seed: int):
        scene = build_scene(name, world, np.random.default_rng(seed))
        state = scene.state(0.8)
        return scene.parameters(), state.q, [(b.name, b.T_base_body) for b in state.props]

    (params_a, q_a, props_a), (params_b, q_b, props_b) = placed(7), placed(7)
    assert params_a == params_b and np.array_equal(q_a, q_b)
    assert [(n, T.tolist()) for n, T in props_a] == [(n, T.tolist()) for n, T in props_b]
    params_c, _, _ = placed(8)
    assert params_c.keys() == params_a.keys() and all(params_c[k] != params_a[k] for k in params_a)


def test_nominal_builds_are_unchanged(world):
    q = world.ready()
    middle = 0.5 * (world.link_origin("left_upper_forearm", q) + world.link_origin("left_lower_forearm", q))
    scene = build_scene("hand_approach_forearm", world)
    expected = ApproachPath(world, LEFT, q, middle, (0.4, 1.0, 0.5), 0.07)
    assert scene.motion == (0.35, 0.75)
    assert np.allclose(scene.path.end_base, expected.end_base, atol=1e-12)
    assert np.allclose(scene.path.start_base, expected.start_base, atol=1e-12)
    passing = build_scene("hand_passing", world)
    assert passing.motion == (0.2, 0.9)
    assert np.allclose(passing.path.centre_base, passing_path(world, q, middle, 0.45).centre_base, atol=1e-12)
    for name in SEEDED_SCENES:
        parameters = build_scene(name, world).parameters()
        assert all(v == 0.0 for k, v in parameters.items() if k.endswith("direction_tilt_deg")), name


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_seeded_scenes_keep_their_character(world, seed):
    passing = build_scene("hand_passing", world, np.random.default_rng(seed))
    gaps = [
        world.palm_gap(prop(passing.state(p), "hand_palm").T_base_body[:3, 3], LEFT, passing.q_ready)
        for p in np.linspace(0, 1, 41)
    ]
    assert min(gaps) >= 0.45 - 1e-3
    sleeve = build_scene("sleeve_left_arm", world, np.random.default_rng(seed))
    assert all(b.kind != LABEL_OBSTACLE for p in (0.0, 0.3, 0.7) for b in sleeve.state(p).props)
    approach = build_scene("hand_approach_forearm", world, np.random.default_rng(seed))
    end = approach.state(1.0)
    assert 0.05 <= approach.gap_m <= 0.10
    assert world.palm_gap(prop(end, "hand_palm").T_base_body[:3, 3], LEFT, end.q) == pytest.approx(
        approach.gap_m, abs=1e-3
    )
    assert 0.3 <= approach.motion[0] and approach.motion[1] <= 0.9
