"""The scripted scenes of the simulator (issue 4, part 5). A scene maps the phase of the run,
0 at the first frame and 1 at the last, to the joint positions and the props in view; gaps are
measured against the true meshes when the scene is built, so "stops 7 cm away" is exact."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import trimesh

from baxter_guard.sim import props
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.paths import ApproachPath, PassingPath
from baxter_guard.sim.world import LEFT, World


@dataclass
class SceneState:
    q: np.ndarray
    props: list[Body]


def smoothstep(phase: float, start: float, end: float) -> float:
    """0 before `start`, 1 after `end`, a smooth (C1) ramp between."""
    s = np.clip((phase - start) / (end - start), 0.0, 1.0)
    return float(s * s * (3.0 - 2.0 * s))


class Scene(ABC):
    name: str
    description: str
    default_frames = 150  # 5 s at 30 Hz

    def __init__(self, world: World):
        self.world = world
        self.q_ready = world.ready()
        self._background = [props.table(), props.wall()]
        self.hand = props.HumanHand()

    def background(self) -> list[Body]:
        return self._background

    def left_forearm_middle(self, q: np.ndarray) -> np.ndarray:
        return 0.5 * (self.world.link_origin("left_upper_forearm", q) + self.world.link_origin("left_lower_forearm", q))

    @abstractmethod
    def state(self, phase: float) -> SceneState:
        """Joints and props at `phase` in [0, 1]."""


class _HandApproach(Scene):
    """A hand comes in along `direction` and stops `gap_m` from the left arm near `target`."""

    gap_m: float
    motion = (0.35, 0.75)  # phases: the sphere model has a third of the run to converge first

    def target(self) -> np.ndarray:
        return self.left_forearm_middle(self.q_ready)

    def direction(self):
        return (0.4, 1.0, 0.5)  # from the front, outside and above the left arm

    def __init__(self, world: World):
        super().__init__(world)
        self.path = ApproachPath(world, LEFT, self.q_ready, self.target(), self.direction(), self.gap_m)

    def extra(self) -> list[Body]:
        return []

    def state(self, phase: float) -> SceneState:
        hand = self.hand.bodies(self.path.palm_base(smoothstep(phase, *self.motion)), self.path.direction_base)
        return SceneState(self.q_ready, self.background() + self.extra() + hand)


class HandApproachForearm(_HandApproach):
    name = "hand_approach_forearm"
    description = "a hand approaches the left forearm and stops 7 cm away"
    gap_m = 0.07


class HandNearElbow(_HandApproach):
    name = "hand_near_elbow"
    description = "a hand comes down to 3 cm above the left elbow"
    gap_m = 0.03

    def target(self) -> np.ndarray:
        return self.world.link_origin("left_lower_elbow", self.q_ready)

    def direction(self):
        return (0.3, 0.3, 1.0)


class HandOccluding(_HandApproach):
    name = "hand_occluding"
    description = "a hand between the camera and the left forearm, 6 cm from it, hiding part of it"
    gap_m = 0.06

    def direction(self):
        towards_camera = self.world.camera_position_base - self.target()
        return towards_camera / np.linalg.norm(towards_camera)


class BoxInGripperHandLeft(_HandApproach):
    name = "box_in_gripper_hand_left"
    description = "the right gripper holds a box (the object to operate) while a hand nears the left arm to 8 cm"
    gap_m = 0.08

    def direction(self):
        return (0.6, 0.8, 0.0)  # level, from the front-outside

    def __init__(self, world: World):
        super().__init__(world)
        self._box = props.HeldBox().body(world.T_base_link("right_gripper", self.q_ready))

    def extra(self) -> list[Body]:
        return [self._box]


class HandPassing(Scene):
    name = "hand_passing"
    description = "a hand passes in front of the left arm, never nearer than 0.45 m"
    gap_m = 0.45

    def __init__(self, world: World):
        super().__init__(world)
        self.path = passing_path(world, self.q_ready, self.left_forearm_middle(self.q_ready), self.gap_m)

    def state(self, phase: float) -> SceneState:
        hand = self.hand.bodies(self.path.palm_base(smoothstep(phase, 0.2, 0.9)), self.path.direction_base)
        return SceneState(self.q_ready, self.background() + hand)


class SleeveLeftArm(Scene):
    name = "sleeve_left_arm"
    description = "a sleeve (not in the URDF, 1.5 cm over the link's hull) on the left forearm while the arm moves; no obstacle"
    thickness_m = 0.015
    link = "left_upper_forearm"  # the forearm, from joint w0 to joint w1

    def __init__(self, world: World):
        super().__init__(world)
        T_link_base = np.linalg.inv(world.T_base_link(self.link, self.q_ready))
        parts = [b.mesh_base.copy().apply_transform(T_link_base) for b in world.meshes.bodies(self.q_ready) if b.link == self.link]
        self.sleeve = props.Sleeve(trimesh.util.concatenate(parts), self.thickness_m, self.link, LEFT)

    def joints(self, phase: float) -> np.ndarray:
        wave = np.sin(2 * np.pi * phase)
        return self.world.with_joints(self.q_ready, left_s0=0.25 * wave, left_e1=-0.2 * wave)

    def state(self, phase: float) -> SceneState:
        q = self.joints(phase)
        return SceneState(q, self.background() + [self.sleeve.body(self.world.T_base_link(self.link, q))])


class ArmMovingObstacleStatic(Scene):
    name = "arm_moving_obstacle_static"
    description = "the left arm swings while a hand holds still 12 cm from its forearm's middle pose"
    gap_m = 0.12

    def __init__(self, world: World):
        super().__init__(world)
        self.path = ApproachPath(world, LEFT, self.q_ready, self.left_forearm_middle(self.q_ready),
                                 (0.5, 1.0, 0.3), self.gap_m)

    def joints(self, phase: float) -> np.ndarray:
        wave = np.sin(2 * np.pi * 1.5 * phase)
        return self.world.with_joints(self.q_ready, left_s0=0.3 * wave, left_e1=0.25 * wave)

    def state(self, phase: float) -> SceneState:
        hand = self.hand.bodies(self.path.palm_base(1.0), self.path.direction_base)
        return SceneState(self.joints(phase), self.background() + hand)


def passing_path(world: World, q: np.ndarray, target_base: np.ndarray, gap_m: float) -> PassingPath:
    """A sideways pass in front of (towards the camera from) and a little above the left arm."""
    return PassingPath(world, LEFT, q, target_base, outward_base=(1.0, 0.25, 0.3), along_base=(0.0, -1.0, 0.0), gap_m=gap_m)


SCENES: dict[str, type[Scene]] = {
    cls.name: cls
    for cls in (HandApproachForearm, HandNearElbow, HandPassing, SleeveLeftArm, BoxInGripperHandLeft,
                ArmMovingObstacleStatic, HandOccluding)
}


def build_scene(name: str, world: World) -> Scene:
    """The scene called `name`, built for `world`; ValueError listing the known names otherwise."""
    if name not in SCENES:
        raise ValueError(f"unknown scene '{name}'; known scenes: {', '.join(SCENES)}")
    return SCENES[name](world)
