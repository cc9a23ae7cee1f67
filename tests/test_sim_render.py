"""The simulator's mesh ray caster (baxter_guard.sim.raycast) and the posed Baxter meshes
(baxter_guard.sim.meshes), against closed-form depth (baxter_guard.testing.analytic) and brute force."""

from __future__ import annotations

import gc
from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from baxter_guard.camera import default_T_camera_base, invert_transform, look_at, project
from baxter_guard.config import CameraConfig
from baxter_guard.result import LABEL_OBJECT, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT
from baxter_guard.robot import PinocchioRobot
from baxter_guard.sim import ARM_LEFT, ARM_NONE, ARM_RIGHT, BaxterMeshes, Body, KinectModel, PreparedScene, cast
from baxter_guard.sim.poses import baxter_ready
from baxter_guard.sim.raycast import SURFACES
from baxter_guard.testing import analytic as an

KINECT = CameraConfig()
# An arbitrary robot base pose: test scenes are built in the camera frame and moved to the base.
T_CAMERA_BASE = look_at(eye_base=[1.5, -0.4, 0.6], target_base=[0.0, 0.2, 0.1])
T_BASE_CAMERA = invert_transform(T_CAMERA_BASE)

SPHERE_CENTRE, SPHERE_RADIUS = np.array([0.1, -0.05, 1.2]), 0.2
# 20·4⁵ = 20480 faces. All vertices lie on the sphere, so the polytope is inside the ball and
# its surface is at most r − min(face plane distance) ≈ r·α²/6 ≈ 0.04 mm inside it (α ≈ 2° the
# edge angle); `faceting_error` computes the exact bound of the mesh used.
SPHERE_SUBDIVISIONS = 5


def in_base(mesh_camera: trimesh.Trimesh) -> trimesh.Trimesh:
    return mesh_camera.copy().apply_transform(T_BASE_CAMERA)


def wall(z: float) -> trimesh.Trimesh:
    """A 20 m square slab whose front face is the plane z = `z` (camera frame)."""
    slab = trimesh.creation.box(extents=[20.0, 20.0, 0.1])
    return slab.apply_translation([0.0, 0.0, z + 0.05])


def sphere() -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=SPHERE_RADIUS).apply_translation(
        SPHERE_CENTRE
    )


def faceting_error(mesh: trimesh.Trimesh, centre: np.ndarray, radius: float) -> float:
    """How far inside the sphere the inscribed polytope's surface can be."""
    return radius - float(np.min(np.abs(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles[:, 0] - centre))))


def _brute_force_first_hits(
    triangles: np.ndarray, origins: np.ndarray, directions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Möller–Trumbore of every ray o + t·d (N, 3) against every triangle (F, 3, 3): (t, triangle)
    of each ray's nearest hit with t > 0, (inf, −1) where there is none."""
    origins = np.broadcast_to(origins, directions.shape)
    v0, e1, e2 = triangles[:, 0], triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    t_first, first = np.full(len(directions), np.inf), np.full(len(directions), -1)
    chunk = max(1, 2_000_000 // len(triangles))
    for start in range(0, len(directions), chunk):
        o, d = origins[start : start + chunk, None, :], directions[start : start + chunk, None, :]
        p = np.cross(d, e2)
        det = np.einsum("nfj,fj->nf", p, e1)
        s = o - v0
        qv = np.cross(s, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.einsum("nfj,nfj->nf", s, p) / det
            b = np.einsum("nfj,nfj->nf", qv, d) / det
            t = np.einsum("nfj,fj->nf", qv, e2) / det
            ok = (np.abs(det) > 1e-15) & (a >= 0) & (b >= 0) & (a + b <= 1) & (t > 0)
        t = np.where(ok, t, np.inf)
        i = np.argmin(t, axis=1)
        t_first[start : start + chunk] = t[np.arange(len(i)), i]
        first[start : start + chunk] = np.where(np.isfinite(t_first[start : start + chunk]), i, -1)
    return t_first, first


def _triangles_camera(bodies: list[Body], T_camera_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every triangle (F, 3, 3) of the bodies in the camera frame, from their base-frame meshes,
    and the index of the body owning each."""
    triangles = [b.mesh_base.triangles @ T_camera_base[:3, :3].T + T_camera_base[:3, 3] for b in bodies]
    return np.concatenate(triangles), np.concatenate([np.full(len(t), i) for i, t in enumerate(triangles)])


def _pixel_rays(camera: CameraConfig, offsets: np.ndarray | None = None) -> np.ndarray:
    """The camera-frame ray (H·W, 3) of every pixel (eq. 1), z = 1."""
    u, v = np.meshgrid(np.arange(camera.width, dtype=float), np.arange(camera.height, dtype=float))
    if offsets is not None:
        u, v = u + offsets[..., 0], v + offsets[..., 1]
    return np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1).reshape(-1, 3)


@pytest.fixture(scope="module")
def wall_and_sphere():
    bodies = [Body("wall", LABEL_OTHER, in_base(wall(2.0))), Body("ball", LABEL_OBSTACLE, in_base(sphere()))]
    hits = cast(bodies, KINECT, T_CAMERA_BASE)
    truth = an.render(
        an.AnalyticScene(
            obstacles=[an.Sphere(SPHERE_CENTRE, SPHERE_RADIUS)], background=an.Plane([0, 0, 2.0], [0, 0, 1.0])
        ),
        KINECT,
    )
    return hits, truth


def test_plane_depth_is_exact(wall_and_sphere):
    hits, truth = wall_and_sphere
    on_wall = truth.kind == an.KIND_BACKGROUND
    assert (hits.body[on_wall] == 0).all()
    np.testing.assert_allclose(hits.depth_m[on_wall], 2.0, atol=1e-9)
    np.testing.assert_allclose(hits.point_camera[..., 2], hits.depth_m, atol=0, rtol=0, equal_nan=True)
    # The wall's normal faces the camera; incidence = angle between the ray and the optical axis.
    np.testing.assert_allclose(hits.normal_camera[on_wall], np.tile([0.0, 0.0, -1.0], (on_wall.sum(), 1)), atol=1e-9)
    v, u = np.nonzero(on_wall)
    ray = np.column_stack([(u - KINECT.cx) / KINECT.fx, (v - KINECT.cy) / KINECT.fy, np.ones(len(u))])
    np.testing.assert_allclose(hits.incidence_rad[on_wall], np.arccos(1.0 / np.linalg.norm(ray, axis=1)), atol=1e-9)


def test_sphere_depth_within_faceting_error(wall_and_sphere):
    hits, truth = wall_and_sphere
    bound = faceting_error(sphere(), SPHERE_CENTRE, SPHERE_RADIUS)
    assert bound < 1e-4
    mesh_ball = hits.body == 1
    true_ball = truth.kind == an.KIND_OBSTACLE
    # The polytope lies inside the ball: every ray hitting it hits the ball, and later.
    assert not (mesh_ball & ~true_ball).any()
    error = hits.depth_m[mesh_ball] - truth.z_m[mesh_ball]
    theta = hits.incidence_rad[mesh_ball]
    assert (error > -1e-9).all()
    assert (error <= bound / np.cos(theta) + 1e-9).all()
    assert error[theta < np.deg2rad(70)].max() < 1e-3
    # Rays the polytope misses pass the ball at its silhouette: at most a pixel ring of them.
    lost = true_ball & ~mesh_ball
    radius_px = KINECT.fx * SPHERE_RADIUS / SPHERE_CENTRE[2]
    assert lost.sum() < 2 * np.pi * radius_px * 0.2
    assert (hits.body[lost] == 0).all()


def test_ideal_kinect_depth_matches_closed_form(wall_and_sphere):
    _, truth = wall_and_sphere
    bodies = [Body("wall", LABEL_OTHER, in_base(wall(2.0))), Body("ball", LABEL_OBSTACLE, in_base(sphere()))]
    depth, hits = KinectModel.ideal().render(PreparedScene(bodies, T_CAMERA_BASE), KINECT, np.random.default_rng(0))
    np.testing.assert_array_equal(depth, np.rint(hits.depth_m * 1000.0).astype(np.uint16))
    same = ((hits.body == 1) & (truth.kind == an.KIND_OBSTACLE)) | (
        (hits.body == 0) & (truth.kind == an.KIND_BACKGROUND)
    )
    # Off the sphere's rim (where faceting error/cos θ grows past 1 mm) the image is exact to
    # the millimetre rounding: depths differ by at most one unit, the exact z by < 0.5 mm.
    rim = hits.incidence_rad > np.deg2rad(80)
    compare = same & ~rim
    assert compare.sum() > 0.99 * KINECT.width * KINECT.height
    assert np.abs(depth[compare].astype(int) - truth.depth[compare].astype(int)).max() <= 1
    assert np.abs(hits.depth_m[compare] - truth.z_m[compare]).max() < 5e-4


def test_pixel_offsets_move_the_ray():
    """A plane z = 2 + 0.5·x: through pixel u + du the depth is 2 / (1 − 0.5·(u + du − cx)/fx)."""
    camera = CameraConfig(width=40, height=30, cx=19.5, cy=14.5)
    plane = trimesh.Trimesh(
        vertices=[[-5, -5, -0.5], [5, -5, 4.5], [5, 5, 4.5], [-5, 5, -0.5]], faces=[[0, 1, 2], [0, 2, 3]]
    )
    rng = np.random.default_rng(3)
    offsets = rng.uniform(-0.5, 0.5, (camera.height, camera.width, 2))
    hits = cast([Body("plane", LABEL_OTHER, in_base(plane))], camera, T_CAMERA_BASE, offsets)
    u = np.arange(camera.width)[None, :] + offsets[..., 0]
    np.testing.assert_allclose(hits.depth_m, 2.0 / (1.0 - 0.5 * (u - camera.cx) / camera.fx), atol=1e-9)
    v = np.arange(camera.height)[:, None] + offsets[..., 1]
    ray = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1)
    normal = np.array([-0.5, 0.0, 1.0]) / np.sqrt(1.25)
    np.testing.assert_allclose(
        hits.incidence_rad, np.arccos(np.abs(ray @ normal) / np.linalg.norm(ray, axis=-1)), atol=1e-9
    )


def test_first_hit_distances():
    scene = PreparedScene([Body("wall", LABEL_OTHER, in_base(wall(2.0)))], T_CAMERA_BASE)
    origins = np.array([[0.075, 0.0, 0.0], [0.0, 0.3, 1.0], [0.0, 0.0, 2.5]])
    directions = np.array([[0.0, 0.0, 2.0], [0.6, 0.0, 0.8], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(scene.first_hit(origins, directions), [2.0, 1.25, np.inf], atol=1e-9)


def test_bad_inputs_are_named():
    bodies = [Body("wall", LABEL_OTHER, wall(2.0))]
    with pytest.raises(ValueError, match="T_camera_base must be a rigid"):
        PreparedScene(bodies, np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="pixel_offsets"):
        PreparedScene(bodies, np.eye(4)).cast(KINECT, np.zeros((480, 640)))
    with pytest.raises(ValueError, match="same shape"):
        PreparedScene(bodies, np.eye(4)).first_hit(np.zeros((2, 3)), np.ones((3, 3)))


def test_empty_scene_misses_everything():
    hits = cast([], CameraConfig(width=8, height=6), np.eye(4))
    assert (hits.body == -1).all() and np.isnan(hits.depth_m).all()


# --------------------------------------------------------------------------------------------
# Posed bodies: one BVH per mesh object, rays culled per body

WIDE = CameraConfig(width=64, height=48, fx=50.0, fy=50.0, cx=31.5, cy=23.5)  # ±33° across


def random_pose(rng: np.random.Generator, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
    T[:3, 3] = p
    return T


def test_a_posed_body_renders_like_its_mesh_moved_to_the_base():
    rng = np.random.default_rng(4)
    ball_local = trimesh.creation.icosphere(subdivisions=3, radius=0.2)
    box_local = trimesh.creation.box(extents=[0.3, 0.1, 0.2])
    T_base_ball = T_BASE_CAMERA @ random_pose(rng, [0.1, 0.0, 1.2])
    T_base_box = T_BASE_CAMERA @ random_pose(rng, [-0.15, 0.1, 1.0])
    posed = [
        Body("wall", LABEL_OTHER, wall(2.0), T_base_body=T_BASE_CAMERA),
        Body("ball", LABEL_OBSTACLE, ball_local, T_base_body=T_base_ball),
        Body("box", LABEL_OBSTACLE, box_local, T_base_body=T_base_box),
    ]
    baked = [Body(b.name, b.kind, b.mesh_base) for b in posed]
    assert baked[1].mesh_base is baked[1].mesh  # at the identity pose the base-frame mesh is the mesh
    np.testing.assert_allclose(
        posed[1].mesh_base.vertices, ball_local.vertices @ T_base_ball[:3, :3].T + T_base_ball[:3, 3], atol=1e-12
    )
    offsets = rng.uniform(-0.5, 0.5, (KINECT.height, KINECT.width, 2))
    for pixel_offsets in (None, offsets):
        a = cast(posed, KINECT, T_CAMERA_BASE, pixel_offsets)
        b = cast(baked, KINECT, T_CAMERA_BASE, pixel_offsets)
        assert {0, 1, 2} <= set(np.unique(a.body))
        # Embree picks triangles in float32 in different frames: a ray through an edge may take
        # either neighbour, so compare the geometry where the two agree on the triangle's body.
        assert (a.body != b.body).mean() < 1e-3
        same = a.body == b.body
        np.testing.assert_allclose(a.depth_m[same], b.depth_m[same], atol=1e-9)
        np.testing.assert_allclose(a.normal_camera[same], b.normal_camera[same], atol=1e-9)


def translation(p) -> np.ndarray:
    return trimesh.transformations.translation_matrix(p)


def boxes_around_the_view() -> list[Body]:
    """Bodies (camera frame = base frame) in every position a pixel window of WIDE handles."""
    rng = np.random.default_rng(5)
    return [
        Body(
            "centre",
            LABEL_OBSTACLE,
            trimesh.creation.box(extents=[0.4, 0.3, 0.2]),
            T_base_body=random_pose(rng, [0.0, 0.0, 1.5]),
        ),
        # Just off the left border: x ≤ −0.6435 at z ≤ 1.01 projects to u ≤ −0.36, so only rays
        # moved left reach it.
        Body(
            "left",
            LABEL_OBSTACLE,
            trimesh.creation.box(extents=[0.2, 0.2, 0.02]),
            T_base_body=translation([-0.7435, 0.0, 1.0]),
        ),
        # Across the camera plane, to the right (z from −1 to 1): its projection is unbounded.
        Body(
            "across",
            LABEL_OBSTACLE,
            trimesh.creation.box(extents=[0.2, 0.2, 2.0]),
            T_base_body=translation([0.45, -0.1, 0.0]),
        ),
        Body(
            "behind",
            LABEL_OBSTACLE,
            trimesh.creation.box(extents=[1.0, 1.0, 1.0]),
            T_base_body=random_pose(rng, [0.0, 0.0, -2.0]),
        ),
        # Cut by the image's corner.
        Body(
            "corner",
            LABEL_OBSTACLE,
            trimesh.creation.icosphere(subdivisions=1, radius=0.3),
            T_base_body=random_pose(rng, [1.9, 1.3, 3.0]),
        ),
        Body("wall", LABEL_OTHER, wall(4.0)),
    ]


@pytest.mark.parametrize("offset_px", [0.0, 3.0])
def test_culling_keeps_every_ray_that_can_hit(offset_px):
    """Every pixel against every triangle (brute force): the culled cast finds the same first
    hit, including rays moved by up to `offset_px` pixels past a box's window."""
    bodies = boxes_around_the_view()
    offsets = np.random.default_rng(6).uniform(-offset_px, offset_px, (WIDE.height, WIDE.width, 2))
    hits = cast(bodies, WIDE, np.eye(4), offsets)
    triangles, owner = _triangles_camera(bodies, np.eye(4))
    t, triangle = _brute_force_first_hits(triangles, np.zeros(3), _pixel_rays(WIDE, offsets))
    np.testing.assert_array_equal(hits.body.ravel(), np.where(triangle >= 0, owner[triangle], -1))
    np.testing.assert_allclose(hits.depth_m.ravel(), np.where(triangle >= 0, t, np.nan), atol=1e-9)
    seen = {bodies[i].name for i in np.unique(hits.body) if i >= 0}
    assert seen >= {"centre", "across", "corner", "wall"} and "behind" not in seen
    assert ("left" in seen) == (offset_px > 1.0)


def test_a_camera_inside_a_body_sees_its_inside():
    room = Body(
        "room",
        LABEL_OTHER,
        trimesh.creation.box(extents=[3.0, 2.0, 4.0]),
        T_base_body=random_pose(np.random.default_rng(9), [0.2, -0.1, 0.3]),
    )
    hits = cast([room], WIDE, np.eye(4))
    t, triangle = _brute_force_first_hits(_triangles_camera([room], np.eye(4))[0], np.zeros(3), _pixel_rays(WIDE))
    assert (triangle >= 0).all() and hits.hit.all()
    np.testing.assert_allclose(hits.depth_m.ravel(), t, atol=1e-9)
    # The normals face the camera (the box's are outward, so they are flipped).
    assert (np.einsum("ij,ij->i", hits.normal_camera.reshape(-1, 3), _pixel_rays(WIDE)) < 0).all()


@pytest.mark.parametrize("shared_origin", [True, False])
def test_first_hit_against_brute_force(shared_origin):
    bodies = boxes_around_the_view()
    rng = np.random.default_rng(10)
    n = 3000
    origins = np.broadcast_to([0.075, 0.0, 0.0], (n, 3)) if shared_origin else rng.uniform(-0.5, 0.5, (n, 3))
    directions = rng.normal(size=(n, 3)) * [0.5, 0.5, 1.0] + [0.0, 0.0, 0.8]
    distance = PreparedScene(bodies, np.eye(4)).first_hit(origins, directions)
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    t, _ = _brute_force_first_hits(_triangles_camera(bodies, np.eye(4))[0], origins, unit)
    assert np.isfinite(t).mean() > 0.5 and np.isinf(t).any()
    np.testing.assert_allclose(distance, t, atol=1e-9)


def test_visible_from_is_the_first_hit_rule():
    """A point sees the source iff the first surface on the source's ray to it is no nearer
    than the point minus the tolerance: brute force on points of every surface of the scene."""
    T_base_plate = translation([0.3, 0.2, 1.2]) @ trimesh.transformations.rotation_matrix(0.3, [1.0, 0.0, 0.0])
    bodies = boxes_around_the_view() + [
        Body("plate", LABEL_OBJECT, trimesh.creation.box(extents=[0.3, 0.3, 0.002]), T_base_body=T_base_plate)
    ]
    source = np.array([-0.3, 0.15, 0.0])
    scene = PreparedScene(bodies, np.eye(4))
    hits = scene.cast(WIDE)
    points = hits.point_camera[hits.hit]
    triangles = _triangles_camera(bodies, np.eye(4))[0]
    for tolerance in (0.001, 0.005):
        visible = scene.visible_from(source, points, tolerance)
        distance = np.linalg.norm(points - source, axis=1)
        t, _ = _brute_force_first_hits(triangles, source, (points - source) / distance[:, None])
        np.testing.assert_array_equal(visible, t >= distance - tolerance)
        assert visible.sum() > 100 and (~visible).sum() > 100, tolerance
    # A point on the 2 mm plate's far face is behind its near face: shadowed unless the
    # tolerance exceeds the ~2 mm between them.
    p_back = (T_base_plate @ [0.0, 0.0, 0.001, 1.0])[:3]
    assert (
        scene.visible_from(source, p_back[None], 0.005)[0] and not scene.visible_from(source, p_back[None], 0.0005)[0]
    )
    assert scene.visible_from(source, np.zeros((0, 3)), 0.005).shape == (0,)
    with pytest.raises(ValueError, match="more than tolerance_m"):
        scene.visible_from(source, source[None], 0.005)


def test_a_mesh_is_built_once_and_follows_its_pose():
    builds = SURFACES.builds
    box = trimesh.creation.box(extents=[0.4, 0.4, 0.2])
    for z in (1.0, 1.5, 2.0):
        hits = cast([Body("box", LABEL_OBSTACLE, box, T_base_body=translation([0.0, 0.0, z]))], WIDE, np.eye(4))
        assert hits.depth_m[24, 32] == pytest.approx(z - 0.1, abs=1e-12)
    assert SURFACES.builds == builds + 1
    box.apply_translation([0.0, 0.0, 0.5])  # an edit in place is noticed: the BVH is rebuilt
    hits = cast([Body("box", LABEL_OBSTACLE, box, T_base_body=translation([0.0, 0.0, 1.0]))], WIDE, np.eye(4))
    assert hits.depth_m[24, 32] == pytest.approx(1.4, abs=1e-12)
    assert SURFACES.builds == builds + 2


def test_meshes_made_every_frame_do_not_pile_up():
    gc.collect()
    entries, builds = len(SURFACES), SURFACES.builds
    for frame in range(20):
        ball = trimesh.creation.icosphere(subdivisions=2, radius=0.1).apply_translation([0.0, 0.0, 1.0 + 0.01 * frame])
        cast([Body("ball", LABEL_OBSTACLE, ball)], WIDE, np.eye(4))
    assert SURFACES.builds == builds + 20
    del ball
    gc.collect()
    assert len(SURFACES) <= entries


def test_body_poses_are_checked_and_frozen():
    mesh = trimesh.creation.box()
    with pytest.raises(ValueError, match="body 'b': T_base_body must be a rigid"):
        Body("b", LABEL_OTHER, mesh, T_base_body=np.diag([1.0, 1.0, 2.0, 1.0]))
    with pytest.raises(ValueError, match="body 'b': T_base_body must be a finite 4x4"):
        Body("b", LABEL_OTHER, mesh, T_base_body=np.eye(3))
    body = Body("b", LABEL_OTHER, mesh)
    np.testing.assert_array_equal(body.T_base_body, np.eye(4))
    assert body.key == id(mesh) and body.mesh_base is mesh
    with pytest.raises(AttributeError):
        body.T_base_body = np.eye(4)
    with pytest.raises(ValueError):
        body.T_base_body[0, 3] = 1.0  # read-only


# --------------------------------------------------------------------------------------------
# URDF visuals: primitives and mesh files

SMALL_URDF = """<robot name="small">
  <link name="base"><visual><origin xyz="0 0 0.1"/><geometry><box size="0.2 0.4 0.2"/></geometry></visual></link>
  <link name="arm">
    <visual><origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="1.0"/></geometry></visual>
    <visual><origin xyz="1.0 0 0"/><geometry><sphere radius="0.1"/></geometry></visual>
    <visual><geometry><mesh filename="cube.stl" scale="1 2 1"/></geometry></visual>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


def small_robot(tmp_path) -> SimpleNamespace:
    """What BaxterMeshes needs of a Robot, for a one-joint URDF with every kind of visual."""
    trimesh.creation.box(extents=[0.1, 0.1, 0.1]).export(tmp_path / "cube.stl")
    urdf = tmp_path / "small.urdf"
    urdf.write_text(SMALL_URDF)
    return SimpleNamespace(urdf_path=urdf, pinocchio=PinocchioRobot(urdf), joint_names=["j"])


def test_urdf_primitives_and_meshes_are_posed(tmp_path):
    meshes = BaxterMeshes(small_robot(tmp_path), arm_roots={"j": ARM_LEFT})
    base, cylinder, ball, cube = meshes.bodies(np.array([np.pi / 2]))  # the arm turned to +y
    assert (base.link, base.arm, cube.link, cube.arm) == ("base", ARM_NONE, "arm", ARM_LEFT)
    np.testing.assert_allclose(base.mesh_base.bounds, [[-0.1, -0.2, 0.0], [0.1, 0.2, 0.2]], atol=1e-12)
    np.testing.assert_allclose(cylinder.mesh_base.bounds, [[-0.05, 0.0, 0.25], [0.05, 1.0, 0.35]], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(ball.mesh_base.vertices - [0.0, 1.0, 0.3], axis=1), 0.1, atol=1e-12)
    # The mesh scale (1, 2, 1) stretches the cube along the link's y, which now points along −x.
    np.testing.assert_allclose(cube.mesh_base.bounds, [[-0.1, -0.05, 0.25], [0.1, 0.05, 0.35]], atol=1e-12)
    # Bodies hold their joint-frame mesh, the same object at every configuration: only the pose moves.
    np.testing.assert_allclose(cube.mesh.bounds, [[-0.05, -0.1, -0.05], [0.05, 0.1, 0.05]], atol=1e-12)
    np.testing.assert_allclose(cube.T_base_body[:3, 3], [0.0, 0.0, 0.3], atol=1e-12)
    again = meshes.bodies(np.array([0.3]))
    assert all(a.mesh is b.mesh for a, b in zip(again, (base, cylinder, ball, cube)))
    with pytest.raises(ValueError, match="1 finite joint positions"):
        meshes.bodies(np.zeros(2))


def test_mesh_trimesh_cannot_load_is_skipped_with_a_warning(tmp_path, monkeypatch):
    robot = small_robot(tmp_path)

    def unreadable(path, **kwargs):
        raise ValueError("unsupported")

    monkeypatch.setattr(trimesh, "load", unreadable)
    with pytest.warns(UserWarning, match="cube.stl"):
        meshes = BaxterMeshes(robot, arm_roots={})
    assert [b.name for b in meshes.bodies(np.zeros(1))] == ["base_0", "arm_0", "arm_1"]


def test_mesh_nobody_can_load_fails_naming_the_urdf(tmp_path):
    robot = small_robot(tmp_path)
    (tmp_path / "cube.stl").write_text("solid x\nnot an stl\n")
    with pytest.raises(ValueError, match="small.urdf: Pinocchio cannot load the visual geometry"):
        BaxterMeshes(robot, arm_roots={})
    with pytest.raises(ValueError, match="arm root joints \\['left_s0'\\] do not exist"):
        BaxterMeshes(robot, arm_roots={"left_s0": ARM_LEFT})


# --------------------------------------------------------------------------------------------
# The real Baxter


@pytest.fixture(scope="module")
def baxter_meshes(baxter):
    return BaxterMeshes(baxter)


@pytest.fixture(scope="module")
def ready(baxter, baxter_meshes):
    q = baxter_ready(baxter.joint_names)
    bodies = baxter_meshes.bodies(q)
    T = default_T_camera_base()
    return q, bodies, PreparedScene(bodies, T), T


def test_baxter_bodies(baxter_meshes, ready):
    _, bodies, _, _ = ready
    assert sum(len(b.mesh.faces) for b in bodies) == baxter_meshes.triangle_count > 300_000
    assert all(b.kind == LABEL_ROBOT for b in bodies)
    links = {b.link: b.arm for b in bodies}
    for link in ("torso", "pedestal", "head", "screen"):
        assert links[link] == ARM_NONE
    for link, arm in links.items():
        if link.startswith(("left_", "l_gripper")):
            assert arm == ARM_LEFT, link
        if link.startswith(("right_", "r_gripper")):
            assert arm == ARM_RIGHT, link
    assert baxter_meshes.link_arm("left_gripper") == ARM_LEFT
    assert baxter_meshes.link_arm("right_hand_link") == ARM_RIGHT
    assert baxter_meshes.link_arm("left_arm_mount") == ARM_NONE
    with pytest.raises(ValueError, match="no link 'nose'"):
        baxter_meshes.link_arm("nose")


def test_baxter_links_move_rigidly_with_kdl_frames(baxter, baxter_meshes, ready):
    """Each body, seen from its own link frame (KDL forward kinematics), is the same at two
    configurations."""
    q, bodies, _, _ = ready
    q2 = q + np.linspace(-0.3, 0.3, len(q))
    for b1, b2 in zip(bodies, baxter_meshes.bodies(q2)):
        T1, T2 = (invert_transform(baxter.kinematics.frame_pose(b1.link, qq)) for qq in (q, q2))
        local1 = b1.mesh_base.vertices @ T1[:3, :3].T + T1[:3, 3]
        local2 = b2.mesh_base.vertices @ T2[:3, :3].T + T2[:3, 3]
        np.testing.assert_allclose(local1, local2, atol=1e-9, err_msg=b1.name)


def _on_a_triangle(
    point: np.ndarray, triangles: np.ndarray, off_plane_m: float = 1e-9, outside_m: float = 1e-5
) -> bool:
    """Whether the point lies on the plane of one of the triangles and inside it (up to
    `outside_m` beyond an edge: embree picks the triangle in float32)."""
    v0, e1, e2 = triangles[:, 0], triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    n = np.cross(e1, e2)
    area2 = np.linalg.norm(n, axis=1)
    w = point - v0
    with np.errstate(divide="ignore", invalid="ignore"):
        off_plane = np.abs(np.einsum("ij,ij->i", n, w)) / area2
        # p = v0 + a·e1 + b·e2: a = ((w × e2)·n)/|n|², b = ((e1 × w)·n)/|n|².
        a = np.einsum("ij,ij->i", np.cross(w, e2), n) / area2**2
        b = np.einsum("ij,ij->i", np.cross(e1, w), n) / area2**2
        longest = np.max(np.linalg.norm(np.stack([e1, e2, e2 - e1], axis=1), axis=2), axis=1)
        eps = outside_m * longest / area2  # a barycentric margin of at least outside_m metres
    return bool(((off_plane < off_plane_m) & (a >= -eps) & (b >= -eps) & (a + b <= 1 + eps)).any())


def _check_against_brute_force(bodies: list[Body], T_camera_base: np.ndarray, hits, pixels) -> None:
    """At the given (v, u) pixels: the first hit is the nearest triangle of all the posed meshes
    (brute force from their base-frame vertices), its body owns that triangle and the hit point
    lies on that body's mesh; misses hit nothing."""
    triangles, owner = _triangles_camera(bodies, T_camera_base)
    for v, u in pixels:
        direction = np.array([(u - KINECT.cx) / KINECT.fx, (v - KINECT.cy) / KINECT.fy, 1.0])
        (t,), (triangle,) = _brute_force_first_hits(triangles, np.zeros(3), direction[None])
        if hits.body[v, u] < 0:
            assert triangle == -1, (u, v)
            continue
        assert hits.depth_m[v, u] == pytest.approx(t, abs=1e-6), (u, v)
        assert hits.body[v, u] == owner[triangle], (u, v)
        p_base = T_camera_base[:3, :3].T @ (hits.point_camera[v, u] - T_camera_base[:3, 3])
        assert _on_a_triangle(p_base, bodies[hits.body[v, u]].mesh_base.triangles), (u, v)


def _sample(mask: np.ndarray, n: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    v, u = np.nonzero(mask)
    pick = rng.choice(len(u), min(n, len(u)), replace=False)
    return list(zip(v[pick], u[pick]))


def test_baxter_render_against_brute_force(ready):
    _, bodies, scene, T = ready
    hits = scene.cast(KINECT)
    assert hits.body.dtype == np.int64
    robot_px = hits.hit
    assert robot_px.sum() > 50_000
    assert np.isin(hits.body[robot_px], np.arange(len(bodies))).all()
    np.testing.assert_array_equal(hits.depth_m[robot_px], hits.point_camera[robot_px][:, 2])
    rng = np.random.default_rng(7)
    _check_against_brute_force(bodies, T, hits, _sample(robot_px, 16, rng) + _sample(~robot_px, 4, rng))


def test_moved_arm_reuses_the_bvhs_and_renders_the_new_pose(baxter, baxter_meshes, ready):
    """Moving the left arm changes only the bodies' poses: no BVH is rebuilt, and the image
    follows the new pose (brute force where the image changed)."""
    q, bodies, scene, T = ready
    before = scene.cast(KINECT)
    builds = SURFACES.builds
    q2 = q.copy()
    for joint, offset in (("left_s0", 0.5), ("left_s1", -0.3), ("left_e1", 0.6), ("left_w1", -0.5)):
        q2[baxter.joint_names.index(joint)] += offset
    bodies2 = baxter_meshes.bodies(q2)
    hits = PreparedScene(bodies2, T).cast(KINECT)
    assert SURFACES.builds == builds
    changed = hits.body != before.body
    assert changed.sum() > 2000
    left = np.array([b.arm == ARM_LEFT for b in bodies2])
    assert (
        left[before.body[changed]] | left[hits.body[changed]] | (before.body[changed] < 0) | (hits.body[changed] < 0)
    ).all()
    rng = np.random.default_rng(8)
    _check_against_brute_force(bodies2, T, hits, _sample(changed, 16, rng) + _sample(hits.hit & ~changed, 4, rng))
    # The gripper is drawn where the forward kinematics now put it.
    v, u = np.nonzero(
        np.isin(hits.body, [i for i, b in enumerate(bodies2) if b.link.startswith(("left_gripper_base", "l_gripper"))])
    )
    p_base = baxter.kinematics.frame_pose("left_gripper", q2)[:3, 3]
    uv = project((T[:3, :3] @ p_base + T[:3, 3])[None], KINECT)[0]
    assert len(u) > 100 and abs(u.mean() - uv[0]) < 30 and abs(v.mean() - uv[1]) < 40, (u.mean(), v.mean(), uv)


def test_baxter_arms_project_where_their_kinematics_say(baxter, ready):
    q, bodies, scene, T = ready
    hits = scene.cast(KINECT)
    centre_u = KINECT.cx
    for side, prefix in (("left", ("left_gripper_base", "l_gripper")), ("right", ("right_gripper_base", "r_gripper"))):
        gripper = [i for i, b in enumerate(bodies) if b.link.startswith(prefix)]
        v, u = np.nonzero(np.isin(hits.body, gripper))
        assert len(u) > 200, side
        p_base = baxter.kinematics.frame_pose(f"{side}_gripper", q)[:3, 3]
        uv = project((T[:3, :3] @ p_base + T[:3, 3])[None], KINECT)[0]
        assert np.sign(u.mean() - centre_u) == np.sign(uv[0] - centre_u), side
        assert abs(u.mean() - uv[0]) < 30 and abs(v.mean() - uv[1]) < 40, (side, u.mean(), v.mean(), uv)
    arm = np.array([b.arm for b in bodies])
    left_u = np.nonzero(np.isin(hits.body, np.flatnonzero(arm == ARM_LEFT)))[1].mean()
    right_u = np.nonzero(np.isin(hits.body, np.flatnonzero(arm == ARM_RIGHT)))[1].mean()
    # The camera faces the robot: the robot's left (+y) is the image's right (+x).
    assert left_u > centre_u > right_u


def test_baxter_visibility_agrees_with_first_hits(ready):
    """The projector's shadows on the robot: float32 occlusion rays from the points towards the
    projector against the rule on float64 first hits from it."""
    _, _, scene, _ = ready
    hits = scene.cast(KINECT)
    points = hits.point_camera[hits.hit]
    projector, tolerance = np.array([0.075, 0.0, 0.0]), 0.005
    visible = scene.visible_from(projector, points, tolerance)
    first = scene.first_hit(np.broadcast_to(projector, points.shape), points - projector)
    rule = first >= np.linalg.norm(points - projector, axis=1) - tolerance
    assert (~rule).sum() > 100  # the arms shadow the torso
    assert (visible != rule).sum() <= 1e-4 * len(points), np.flatnonzero(visible != rule)
