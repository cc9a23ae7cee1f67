"""Scenes of real Kinect v1 depth composited with the simulated Baxter: raw values through the
project's raw model, the people-segmentation rule on the real dump, the z-buffer and the
composite keeping the nearest surface, the truth against brute force, and the scripted approach."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from baxter_guard.config import CameraConfig
from baxter_guard.result import LABEL_NONE, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT
from baxter_guard.sim import real_depth
from baxter_guard.sim.composited import background_layer, composite, people_layer, ping_pong, robot_layer
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.scenes import build_scene
from baxter_guard.sim.world import LEFT, World
from triangle_distance import point_mesh_distance

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "fixtures" / "kinect-v1"
CAMERA = CameraConfig()
# Burrus's Kinect v1 calibration, which the project's raw model states: 1/z = a − b·raw (1/m).
A_PER_M, B_PER_M = 3.3309495161, 0.0030711016


def to_base(points_camera: np.ndarray, T_camera_base: np.ndarray) -> np.ndarray:
    R, t = T_camera_base[:3, :3], T_camera_base[:3, 3]
    return (points_camera - t) @ R  # R^T (p − t), row-wise


@pytest.fixture(scope="module")
def data_dir() -> Path:
    path = Path(os.environ.get(real_depth.KINECT_DATA_ENV) or DEFAULT_DATA)
    if not path.is_dir():
        pytest.skip(f"real Kinect v1 depth absent: {path}")
    return path


@pytest.fixture(scope="module")
def people_frames(data_dir):
    return real_depth.read_dump_depth_m(data_dir / real_depth.PEOPLE_DUMP)


@pytest.fixture(scope="module")
def world(baxter) -> World:
    return World.create(baxter)


@pytest.fixture(scope="module")
def office_scene(world, data_dir):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(real_depth.KINECT_DATA_ENV, str(data_dir))
        return build_scene("real_people_office", world)


def test_raw_frames_become_depth_by_the_raw_model(data_dir):
    path = data_dir / real_depth.OFFICE_DUMP
    first = sorted(path.glob("d-*.pgm"))[0]
    raw = real_depth.read_pgm_raw(first)
    assert np.array_equal(raw, np.fromfile(first, dtype="<u2", offset=17).reshape(480, 640))
    depth_m = real_depth.depth_m_from_raw(raw)
    valid = raw != 2047
    assert valid.mean() > 0.8 and not depth_m[~valid].any()
    expected_m = 1.0 / (A_PER_M - B_PER_M * raw[valid].astype(np.float64))
    assert np.abs(depth_m[valid] - expected_m).max() <= 0.0005 + 1e-9  # rounded to the millimetre
    assert 1.65 < depth_m[valid].min() and depth_m[valid].max() < 5.5  # the README's 1.7-5.4 m office
    # Re-quantising a depth lands on the nearest raw step: within half a step b·z² of it.
    z_m = np.array([0.8, 1.6, 2.2, 3.0])
    assert np.abs(real_depth.requantise_depth_mm(z_m) / 1000.0 - z_m).max() <= (0.5 * B_PER_M * z_m**2 + 0.0005).max()


def test_missing_data_variable_is_named(world, monkeypatch, tmp_path):
    monkeypatch.delenv(real_depth.KINECT_DATA_ENV, raising=False)
    with pytest.raises(FileNotFoundError, match=real_depth.KINECT_DATA_ENV):
        build_scene("real_people_office", world)
    missing = tmp_path / "no-such-folder"
    monkeypatch.setenv(real_depth.KINECT_DATA_ENV, str(missing))
    with pytest.raises(FileNotFoundError, match=str(missing)):
        build_scene("real_two_people", world)


def test_people_segmentation_rule_on_the_dump(people_frames):
    """The rule's depth cut lies in an empty band of every frame, and it finds the same two people
    in every frame: the same sizes within 10 % (person 2 has ~46000 pixels in frames 0-3 and
    ~50500 from frame 4 on, as a region the noise links to it) and the same places within 3 cm."""
    sizes, centroids = [], []
    for depth_m in people_frames:
        assert np.count_nonzero((depth_m >= real_depth.PEOPLE_MAX_DEPTH_M) & (depth_m < 2.55)) == 0
        people = real_depth.segment_people(depth_m)
        assert people.max() == 2
        points = real_depth.deproject(depth_m, CAMERA)
        sizes.append([np.count_nonzero(people == k) for k in (1, 2)])
        centroids.append([points[people == k].mean(axis=0) for k in (1, 2)])
        # Person 1 is the nearer one on the image's left, person 2 the one on the right behind it.
        cols = [np.nonzero(people == k)[1].mean() for k in (1, 2)]
        assert cols[0] < 320 < cols[1]
        assert np.median(depth_m[people == 1]) < np.median(depth_m[people == 2])
    sizes, centroids = np.array(sizes), np.array(centroids)
    assert (sizes.min(axis=0) > 0.9 * sizes.max(axis=0)).all()
    assert np.linalg.norm(centroids - centroids.mean(axis=0), axis=-1).max() < 0.03


def test_zbuffer_keeps_the_nearest_point_and_splats():
    camera = CameraConfig()
    # Three points on the ray through pixel (400, 300), one off to the side.
    ray = np.array([(400 - camera.cx) / camera.fx, (300 - camera.cy) / camera.fy, 1.0])
    points = np.array([2.0 * ray, 1.2 * ray, 3.0 * ray, [0.0, 0.0, 1.0]])
    depth, index = real_depth.zbuffer(points, camera, np.array([1, 1, 1, 3]))
    assert depth[300, 400] == pytest.approx(1.2) and index[300, 400] == 1
    centre = (int(camera.cy + 0.5), int(camera.cx + 0.5))  # (0, 0, 1) projects to (319.5, 239.5), rounds to (320, 240)
    assert (index[centre[0] : centre[0] + 3, centre[1] : centre[1] + 3] == 3).all()
    assert np.count_nonzero(index >= 0) == 1 + 9


def test_composite_shows_the_nearer_surface(office_scene, world):
    """Re-doing the scene's render from its inputs: where robot and person overlap, the pixel
    shows the reading of the nearer of the two; the scene's frame is that composite."""
    state = office_scene.state(1.0)
    rng_seed = 3
    frame = office_scene.render(state, CAMERA, KinectModel(), np.random.default_rng(rng_seed))
    robot_mm, hits = KinectModel().render(
        PreparedScene(world.meshes.bodies(state.q), office_scene.T_camera_base_true),
        CAMERA,
        np.random.default_rng(rng_seed),
    )
    approach = office_scene.approaches[0]
    t_camera = office_scene.T_camera_base_true[:3, :3] @ state.translations_base[0]
    people, _, _ = people_layer(
        [(approach.person.frames_m[state.real_frame], approach.person.masks[state.real_frame], t_camera)], CAMERA
    )
    robot = robot_layer(robot_mm, hits.depth_m)
    background = background_layer(office_scene.office_mm[state.real_frame])
    depth, labels, _ = composite([robot, people, background])
    assert np.array_equal(depth, frame.depth) and np.array_equal(labels, frame.truth_labels)

    both = np.isfinite(robot.surface_m) & np.isfinite(people.surface_m)
    person_front = both & (people.surface_m < robot.surface_m)
    robot_front = both & (robot.surface_m < people.surface_m)
    assert np.count_nonzero(person_front) > 200  # the person hides part of the left forearm
    assert np.array_equal(depth[person_front], people.reading_mm[person_front])
    assert np.array_equal(depth[robot_front], robot.reading_mm[robot_front])
    assert (labels[person_front & (depth > 0)] == LABEL_OBSTACLE).all()
    assert (labels[robot_front & (depth > 0)] == LABEL_ROBOT).all()
    assert set(np.unique(labels)) == {LABEL_NONE, LABEL_ROBOT, LABEL_OBSTACLE, LABEL_OTHER}
    # Everywhere: the pixel's reading is that of the surface nearest along its ray.
    surfaces = np.stack([robot.surface_m, people.surface_m, background.surface_m])
    readings = np.stack([robot.reading_mm, people.reading_mm, background.reading_mm])
    nearest = np.argmin(surfaces, axis=0)
    has = np.isfinite(surfaces.min(axis=0))
    assert np.array_equal(depth[has], np.take_along_axis(readings, nearest[None], 0)[0][has])


def test_truth_is_the_exact_distance_of_the_visible_person_points(office_scene, world):
    state = office_scene.state(1.0)
    frame = office_scene.render(state, CAMERA, KinectModel(), np.random.default_rng(0))
    left = frame.truth_arms["left"]
    bodies = world.meshes.bodies(state.q)
    mesh = trimesh.util.concatenate([b.mesh_base for b in bodies if b.kind == LABEL_ROBOT and b.arm == LEFT])
    # The visible person points, rebuilt: the moved points of the obstacle pixels.
    approach = office_scene.approaches[0]
    t_camera = office_scene.T_camera_base_true[:3, :3] @ state.translations_base[0]
    _, moved, index = people_layer(
        [(approach.person.frames_m[state.real_frame], approach.person.masks[state.real_frame], t_camera)], CAMERA
    )
    visible_base = to_base(moved[index[frame.truth_labels == LABEL_OBSTACLE]], office_scene.T_camera_base_true)
    near_vertex, _ = cKDTree(mesh.vertices).query(visible_base)
    candidates = visible_base[np.argsort(near_vertex)[:25]]
    brute = min(point_mesh_distance(p, mesh.vertices, mesh.faces)[0] for p in candidates)
    assert left.distance == pytest.approx(brute, abs=1e-6)
    assert any(np.allclose(left.p_obstacle_base, p) for p in candidates)
    assert point_mesh_distance(left.p_robot_base, mesh.vertices, mesh.faces)[0] < 1e-6
    assert np.linalg.norm(left.p_robot_base - left.p_obstacle_base) == pytest.approx(left.distance, abs=1e-6)


def test_the_person_comes_within_the_scripted_gap(office_scene, world):
    """The approach ends `gap_m` (10 cm) from the left arm on the planning points of all real
    frames; the visible points of the frames there are as near within the noise, and the run
    starts far away. The person never enters the torso."""
    approach = office_scene.approaches[0]
    assert approach.gap_m == pytest.approx(0.10)
    distances = {}
    for phase in (0.0, 0.7, 1.0):
        frame = office_scene.render(office_scene.state(phase), CAMERA, KinectModel(), np.random.default_rng(1))
        distances[phase] = frame.truth_arms["left"].distance
    assert distances[0.0] > 0.45
    assert approach.gap_m - 0.01 <= distances[1.0] <= approach.gap_m + 0.03 < 0.3
    assert approach.gap_m - 0.01 <= distances[0.7] <= approach.gap_m + 0.03
    bodies = world.meshes.bodies(office_scene.q_ready)
    points_base = to_base(
        approach.person.planning_points_camera, office_scene.T_camera_base_true
    ) + approach.translation_base(1.0)
    assert world.surfaces.distance(bodies, LEFT, points_base).distance == pytest.approx(approach.gap_m, abs=5e-4)
    assert world.surfaces.distance(bodies, 0, points_base).distance > 0.05  # torso, head, pedestal


def test_real_frames_cycle_back_and_forth():
    assert [ping_pong(i, 4) for i in range(9)] == [0, 1, 2, 3, 2, 1, 0, 1, 2]
    assert [ping_pong(i, 1) for i in range(3)] == [0, 0, 0]
