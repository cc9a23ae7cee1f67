"""`baxter-guard simulate`: a scene rendered frame by frame through the Kinect model into a
recording (DESIGN §4) with its ground truth."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from baxter_guard.config import CameraConfig
from baxter_guard.recording import RecordingMeta, RecordingWriter
from baxter_guard.sim.kinect import KinectModel
from baxter_guard.sim.raycast import PreparedScene
from baxter_guard.sim.scenes import build_scene
from baxter_guard.sim.truth import frame_truth
from baxter_guard.sim.world import World

FRAME_RATE_HZ = 30.0


def recording_meta(world: World, camera: CameraConfig) -> RecordingMeta:
    return RecordingMeta(
        width=camera.width, height=camera.height, fx=camera.fx, fy=camera.fy, cx=camera.cx, cy=camera.cy,
        depth_unit_m=0.001, T_camera_base=world.T_camera_base, joint_names=list(world.robot.joint_names),
        robot=world.robot.name,
    )


def simulate(world: World, scene_name: str, out_dir: Path, camera: CameraConfig, frames: int | None = None,
             seed: int = 0, kinect: KinectModel | None = None, overwrite: bool = False,
             progress: Callable[[int, int], None] | None = None) -> Path:
    """Render `frames` frames (the scene's default when None) of `scene_name` at 30 Hz into the
    recording `out_dir`, written atomically. `progress(done, total)` is called after each frame."""
    if camera.depth_unit_m != 0.001:
        raise ValueError(f"camera.depth_unit_m: recordings are in millimetres (0.001), got {camera.depth_unit_m}")
    scene = build_scene(scene_name, world)
    n = scene.default_frames if frames is None else frames
    if n < 1:
        raise ValueError(f"frames: must be >= 1, got {n}")
    kinect = kinect or KinectModel()
    rng = np.random.default_rng(seed)
    with RecordingWriter(out_dir, recording_meta(world, camera), overwrite=overwrite) as writer:
        for i in range(n):
            state = scene.state(i / (n - 1) if n > 1 else 1.0)
            bodies = world.meshes.bodies(state.q) + state.props
            depth, hits = kinect.render(PreparedScene(bodies, world.T_camera_base), camera, rng)
            labels, arms = frame_truth(world.surfaces, hits, bodies, depth, world.T_camera_base)
            writer.add(i / FRAME_RATE_HZ, depth, state.q, truth_labels=labels,
                       truth_arms={name: truth.to_json() for name, truth in arms.items()})
            if progress:
                progress(i + 1, n)
    return Path(out_dir)
