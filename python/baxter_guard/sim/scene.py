"""What every scripted scene is: a map from the phase of the run (0 at the first frame, 1 at the
last) to the joints and the props in view, the camera poses it is seen and recorded with, and
how one of its frames becomes a depth image with its ground truth."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from baxter_guard.config import CameraConfig
from baxter_guard.sim import props
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.meshes import Body
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.truth import ArmTruth, frame_truth
from baxter_guard.sim.world import World


@dataclass
class SceneState:
    q: np.ndarray
    props: list[Body]


@dataclass
class RenderedFrame:
    """One simulated frame: the sensor's depth (uint16 mm, 0 = no reading), the per-pixel truth
    labels and the per-arm true collision pair (base frame)."""

    depth: np.ndarray
    truth_labels: np.ndarray
    truth_arms: dict[str, ArmTruth]


def smoothstep(phase: float, start: float, end: float) -> float:
    """0 before `start`, 1 after `end`, a smooth (C1) ramp between."""
    s = np.clip((phase - start) / (end - start), 0.0, 1.0)
    return float(s * s * (3.0 - 2.0 * s))


class Scene(ABC):
    name: str
    description: str
    default_frames = 150  # 5 s at 30 Hz

    def __init__(self, world: World, rng: np.random.Generator | None = None):
        """`rng` draws the scene's free parameters (a seed gives a scene of the same kind, placed
        differently); None keeps each parameter at its nominal value."""
        self.world = world
        self.rng = rng
        self._parameters: dict[str, float] = {}
        self.q_ready = world.ready()
        self._background = [props.table(), props.wall()]
        self.hand = props.HumanHand()

    def uniform(self, nominal: float, low: float, high: float, name: str | None = None) -> float:
        """A free parameter: `nominal` without an rng, else drawn uniformly from [low, high];
        kept in `parameters()` under `name` when given."""
        value = float(nominal if self.rng is None else self.rng.uniform(low, high))
        if name is not None:
            self._parameters[name] = value
        return value

    def parameters(self) -> dict[str, float]:
        """The named free parameters as built (nominal, or drawn from the rng)."""
        return dict(self._parameters)

    def background(self) -> list[Body]:
        return self._background

    @property
    def T_camera_base_true(self) -> np.ndarray:
        """Where the camera really is (rendering and truth)."""
        return self.world.T_camera_base

    @property
    def T_camera_base_recorded(self) -> np.ndarray:
        """What the recording says the camera's pose is (its calibration)."""
        return self.T_camera_base_true

    def left_forearm_middle(self, q: np.ndarray) -> np.ndarray:
        return 0.5 * (self.world.link_origin("left_upper_forearm", q) + self.world.link_origin("left_lower_forearm", q))

    @abstractmethod
    def state(self, phase: float) -> SceneState:
        """Joints and props at `phase` in [0, 1]."""

    def render(
        self, state: SceneState, camera: CameraConfig, kinect: KinectModel, rng: np.random.Generator
    ) -> RenderedFrame:
        """The frame the sensor sees of `state`: ray-cast robot meshes and props through the
        Kinect model, truth from the same hits."""
        bodies = self.world.meshes.bodies(state.q) + state.props
        depth, hits = kinect.render(PreparedScene(bodies, self.T_camera_base_true), camera, rng)
        labels, arms = frame_truth(self.world.surfaces, hits, bodies, depth, self.T_camera_base_true)
        return RenderedFrame(depth, labels, arms)
