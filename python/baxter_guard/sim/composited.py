"""Scenes of real Kinect v1 depth composited with the simulated Baxter: the background and the
people are real frames (sim/real_depth.py), the robot is its meshes rendered through the Kinect
model, and every pixel shows the nearest of the three.

Compositing (`composite`): each layer gives per pixel the depth of its surface along the ray
and the sensor's reading of it (mm, 0 = no reading). The nearest surface wins the pixel and
the pixel shows that surface's reading: the robot's surface is its noise-free ray hit (its
reading the Kinect model's, so a robot hole or shadow stays a hole in front of what is behind),
a person's is its moved real point (its reading that depth re-quantised through the raw model),
the background's is its real reading. Labels follow the winner (robot LABEL_ROBOT, people
LABEL_OBSTACLE, real background LABEL_OTHER), LABEL_NONE where the winner has no reading.
Not modelled: the robot's projector shadows on the real surfaces and theirs on the robot.

People: each real frame is segmented (`real_depth.segment_people`) and a person's points are
moved by one rigid translation per scene frame: it comes along an approach direction towards a
point of an arm and stops `gap_m` from the arm's true meshes, found by sphere tracing the exact
distance of the person's points (the step is the distance left, so no point passes nearer on
the way). The 10 real frames of each dump are cycled back and forth over the run, so the real
noise (and the people's small motions) change every frame.

Truth per arm: the exact distance from the visible real points (the moved person points that won
their pixel and the office's readings, both deprojected, base frame) to the arm's meshes, with
ArmSurfaces.distance, as frame_truth computes it for simulated props: real furniture within
reach of an arm is an obstacle as much as a person is."""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field

import numpy as np

from baxter_guard.camera import invert_transform, transform_points
from baxter_guard.config import CameraConfig
from baxter_guard.result import ARMS, LABEL_NONE, LABEL_OBSTACLE, LABEL_OTHER, LABEL_ROBOT
from baxter_guard.sim import real_depth
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.scene import RenderedFrame, Scene, SceneState, smoothstep
from baxter_guard.sim.truth import ArmSurfaces
from baxter_guard.sim.world import LEFT, RIGHT, World

PLANNING_STRIDE_PX = 3  # the approach is planned on every 3rd row and column of a person's pixels of every frame


@dataclass
class Layer:
    """One source of the composite: per pixel the depth (m) of its surface along the ray (inf:
    none), its reading (uint16 mm, 0 = no reading) and its label."""

    surface_m: np.ndarray
    reading_mm: np.ndarray
    label: int


def composite(layers: list[Layer]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(depth mm, labels, winning layer index, −1 where no layer has a surface) of the nearest
    surface per pixel."""
    surface = np.stack([layer.surface_m for layer in layers])
    reading = np.stack([layer.reading_mm for layer in layers])
    winner = np.argmin(surface, axis=0)
    any_surface = np.isfinite(surface.min(axis=0))
    depth = np.where(any_surface, np.take_along_axis(reading, winner[None], axis=0)[0], 0).astype(np.uint16)
    labels = np.array([layer.label for layer in layers], dtype=np.uint8)[winner]
    labels[depth == 0] = LABEL_NONE
    return depth, labels, np.where(any_surface, winner, -1)


def background_layer(depth_mm: np.ndarray) -> Layer:
    """Real readings as they are: the surface is where the reading says."""
    return Layer(np.where(depth_mm > 0, depth_mm / 1000.0, np.inf), depth_mm, LABEL_OTHER)


def robot_layer(depth_mm: np.ndarray, hit_depth_m: np.ndarray) -> Layer:
    """The robot through the Kinect model: its surface is the noise-free hit of the ray each
    reading came from (KinectModel.render), also where the reading is a hole or a shadow."""
    surface = np.where(np.isfinite(hit_depth_m), hit_depth_m, np.inf)
    return Layer(surface, depth_mm, LABEL_ROBOT)


def people_layer(
    people: list[tuple[np.ndarray, np.ndarray, np.ndarray]], camera: CameraConfig
) -> tuple[Layer, np.ndarray, np.ndarray]:
    """Real people moved and re-projected with a z-buffer: each is (depth image m, its mask,
    translation camera frame); every point is splatted as far as its neighbours land apart.
    Returns the layer, the moved points (N, 3, camera frame) and the index (H, W) of the point
    each pixel shows (−1: none)."""
    moved, footprints = [], []
    for depth_m, mask, t_camera in people:
        grid = real_depth.deproject(depth_m, camera) + t_camera
        uv = np.stack(
            [camera.fx * grid[..., 0] / grid[..., 2] + camera.cx, camera.fy * grid[..., 1] / grid[..., 2] + camera.cy],
            axis=-1,
        )
        moved.append(grid[mask])
        footprints.append(real_depth.grid_footprint(uv, depth_m, mask))
    points = np.concatenate(moved)
    surface, index = real_depth.zbuffer(points, camera, np.concatenate(footprints))
    reading = np.where(
        np.isfinite(surface), real_depth.requantise_depth_mm(np.where(np.isfinite(surface), surface, 0.0)), 0
    )
    return Layer(surface, reading.astype(np.uint16), LABEL_OBSTACLE), points, index


def ping_pong(i: int, n: int) -> int:
    """0, 1, ..., n−1, n−2, ..., 1, 0, 1, ...: frame i of a run cycling n real frames."""
    if n == 1:
        return 0
    k = i % (2 * n - 2)
    return k if k < n else 2 * n - 2 - k


class RealPerson:
    """One person (index 1 = the largest) of every frame of the two-people dump: per frame the
    mask of its pixels, and the camera-frame points of all frames for planning."""

    def __init__(self, frames_m: list[np.ndarray], person: int, camera: CameraConfig):
        self.frames_m = frames_m
        self.masks: list[np.ndarray] = []
        for i, depth_m in enumerate(frames_m):
            people = real_depth.segment_people(depth_m)
            if people.max() < person:
                raise ValueError(
                    f"real frame {i} has {people.max()} people by the segmentation rule, person {person} was asked for"
                )
            self.masks.append(people == person)
        s = PLANNING_STRIDE_PX
        self.planning_points_camera = np.concatenate(
            [real_depth.deproject(d, camera)[::s, ::s][m[::s, ::s]] for d, m in zip(frames_m, self.masks)]
        )


@dataclass
class PersonApproach:
    """A person moved by a translation (base frame) that brings it along `direction_base` to
    `gap_m` from arm `arm`: `travel_m` farther out before the phases `motion`, there after."""

    person: RealPerson
    arm: int
    translation_end_base: np.ndarray
    direction_base: np.ndarray
    gap_m: float
    travel_m: float
    motion: tuple[float, float]

    def translation_base(self, phase: float) -> np.ndarray:
        return self.translation_end_base + (1.0 - smoothstep(phase, *self.motion)) * self.travel_m * self.direction_base


def plan_approach(
    surfaces: ArmSurfaces,
    robot_bodies: list[Body],
    arm: int,
    points_base: np.ndarray,
    target_base: np.ndarray,
    direction_base: np.ndarray,
    gap_m: float,
    start_m: float = 1.5,
    tolerance_m: float = 2e-4,
) -> np.ndarray:
    """The translation that puts `points_base` `gap_m` from arm `arm`, reached coming in along
    `direction_base`: the points' centroid starts `start_m` out from `target_base` and moves in by
    sphere tracing (each step the distance left above the gap) until the gap is met within
    `tolerance_m`."""
    direction = np.asarray(direction_base, float) / np.linalg.norm(direction_base)
    centre = points_base.mean(axis=0)
    s = start_m
    for _ in range(500):
        translation = target_base + s * direction - centre
        left = surfaces.distance(robot_bodies, arm, points_base + translation).distance - gap_m
        if s == start_m and left < 0:
            raise ValueError(
                f"the person is already nearer than {gap_m} m to arm {arm} {start_m} m out from {target_base.tolist()}"
            )
        if left < tolerance_m:
            return translation
        s -= left
    raise ValueError(f"the approach to arm {arm} at {target_base.tolist()} did not reach the gap {gap_m} m")


@dataclass
class CompositedState(SceneState):
    """A composited scene's frame: the robot's joints (no mesh props), which real frame of each
    dump is shown, and each approaching person's translation (base frame)."""

    real_frame: int = 0
    translations_base: list[np.ndarray] = field(default_factory=list)


class _Composited(Scene):
    """Real people (PersonApproach, planned at build time) before the real office and the
    simulated robot at its ready pose; subclasses say who approaches what (`approach_specs`)."""

    default_frames = 150

    def __init__(self, world: World, rng: np.random.Generator | None = None):
        super().__init__(world, rng)
        self._background = []
        self.camera = CameraConfig()
        data = real_depth.kinect_data_dir()
        people_m = real_depth.read_dump_depth_m(data / real_depth.PEOPLE_DUMP)
        self.office_mm = [
            real_depth.depth_mm_from_raw(raw) for raw in real_depth.read_dump_raw(data / real_depth.OFFICE_DUMP)
        ]
        self.real_frames = min(len(people_m), len(self.office_mm))
        self.robot_bodies = world.meshes.bodies(self.q_ready)
        self.approaches = [self._plan(people_m, *spec) for spec in self.approach_specs()]

    @abstractmethod
    def approach_specs(self) -> list[tuple[int, int, np.ndarray, tuple, float, tuple[float, float]]]:
        """(person, arm, target point base, direction base, gap m, motion phases) per person."""

    def forearm_point(self, side: str, fraction: float) -> np.ndarray:
        """The point `fraction` of the way from the elbow joint (w0's link) to the wrist (w1's)."""
        q = self.q_ready
        return (1 - fraction) * self.world.link_origin(f"{side}_upper_forearm", q) + fraction * self.world.link_origin(
            f"{side}_lower_forearm", q
        )

    def _plan(self, people_m, person, arm, target_base, direction_base, gap_m, motion) -> PersonApproach:
        real = RealPerson(people_m, person, self.camera)
        points_base = transform_points(invert_transform(self.T_camera_base_true), real.planning_points_camera)
        direction = np.asarray(direction_base, float) / np.linalg.norm(direction_base)
        end = plan_approach(self.world.surfaces, self.robot_bodies, arm, points_base, target_base, direction, gap_m)
        return PersonApproach(real, arm, end, direction, gap_m, travel_m=0.8, motion=motion)

    def state(self, phase: float) -> CompositedState:
        frame = ping_pong(int(round(phase * (self.default_frames - 1))), self.real_frames)
        return CompositedState(self.q_ready, [], frame, [a.translation_base(phase) for a in self.approaches])

    def _arms_box_base(self, bodies: list[Body]) -> tuple[np.ndarray, np.ndarray]:
        """The axis-aligned box around both arms' meshes (base frame)."""
        vertices = np.vstack([b.mesh_base.vertices for b in bodies if b.kind == LABEL_ROBOT and b.arm in (LEFT, RIGHT)])
        return vertices.min(axis=0), vertices.max(axis=0)

    def render(
        self, state: CompositedState, camera: CameraConfig, kinect: KinectModel, rng: np.random.Generator
    ) -> RenderedFrame:
        """Robot through the Kinect model, real people and real office, composited by the nearest
        surface; truth from the visible real points (people and office)."""
        real_depth.check_camera(camera)
        bodies = self.world.meshes.bodies(state.q)
        robot_mm, hits = kinect.render(PreparedScene(bodies, self.T_camera_base_true), camera, rng)
        R = self.T_camera_base_true[:3, :3]
        people, people_camera, index = people_layer(
            [
                (a.person.frames_m[state.real_frame], a.person.masks[state.real_frame], R @ t_base)
                for a, t_base in zip(self.approaches, state.translations_base)
            ],
            camera,
        )
        depth, labels, winner = composite(
            [robot_layer(robot_mm, hits.depth_m), people, background_layer(self.office_mm[state.real_frame])]
        )
        # The office is real furniture: where it comes within reach of an arm it is an obstacle as
        # much as the people are, so the truth counts every visible real point, people and office.
        visible = (winner == 1) & (depth > 0)
        office = (winner == 2) & (depth > 0)
        v, u = np.nonzero(office)
        z = depth[v, u] / 1000.0
        office_camera = np.column_stack([(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z])
        T_base_camera = invert_transform(self.T_camera_base_true)
        office_base = transform_points(T_base_camera, office_camera)
        lower, upper = self._arms_box_base(bodies)
        near = np.all((office_base > lower - OFFICE_REACH_M) & (office_base < upper + OFFICE_REACH_M), axis=1)
        points_base = np.vstack([transform_points(T_base_camera, people_camera[index[visible]]), office_base[near]])
        arms = {name: self.world.surfaces.distance(bodies, i + 1, points_base) for i, name in enumerate(ARMS)}
        return RenderedFrame(depth, labels, arms)


OFFICE_REACH_M = 0.6  # office points farther than this outside the arms' box cannot be within d_obs of them


class RealPeopleOffice(_Composited):
    name = "real_people_office"
    description = "a real person (Kinect v1 recording) comes to ~10 cm of the left forearm before a real office"

    def approach_specs(self):
        gap = self.uniform(0.10, 0.05, 0.15)
        fraction = self.uniform(0.5, 0.2, 0.9)
        start = self.uniform(0.25, 0.15, 0.35)
        up = self.uniform(0.2, 0.0, 0.4)
        inward = self.uniform(-0.1, -0.3, 0.1)
        return [(2, LEFT, self.forearm_point("left", fraction), (1.0, inward, up), gap, (start, start + 0.4))]


class RealTwoPeople(_Composited):
    name = "real_two_people"
    description = (
        "both real people (Kinect v1 recording) before a real office: one stops 8 cm from the left forearm, "
        "the other 20 cm from the right (its visible points ~25 cm)"
    )

    def approach_specs(self):
        start = self.uniform(0.2, 0.1, 0.3)
        return [
            (
                2,
                LEFT,
                self.forearm_point("left", self.uniform(0.4, 0.1, 0.9)),
                (1.0, self.uniform(-0.1, -0.3, 0.1), self.uniform(0.2, 0.0, 0.4)),
                self.uniform(0.08, 0.05, 0.12),
                (start, start + 0.4),
            ),
            (
                1,
                RIGHT,
                self.forearm_point("right", self.uniform(0.6, 0.1, 0.9)),
                (1.0, self.uniform(0.1, -0.1, 0.3), self.uniform(0.2, 0.0, 0.4)),
                self.uniform(0.20, 0.15, 0.28),
                (start + 0.15, start + 0.6),
            ),
        ]


COMPOSITED_SCENES: dict[str, type[Scene]] = {cls.name: cls for cls in (RealPeopleOffice, RealTwoPeople)}
