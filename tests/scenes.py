"""Analytic test scenes: the small test robot as capsules, a hand-sized sphere near its left arm,
an object beside the left tool and a wall behind, seen by a camera 2 m in front."""

from __future__ import annotations

import numpy as np

from baxter_guard.camera import look_at
from baxter_guard.testing.analytic import AnalyticScene, Box, Plane, Sphere, render, robot_capsules

T_CAMERA_BASE = look_at(eye_base=[2.0, 0, 0.6], target_base=[0.2, 0, 0.6])
CAPSULE_RADIUS = 0.04
OBSTACLE_RADIUS = 0.05
# Remark 5's rule for d_TH (eq. 9) on this robot: just above its capsules' radius, every robot
# superpixel's nearest point to the skeleton (Baxter's thick links need the default 0.10 m).
TEST_ROBOT_THRESHOLD_M = 0.05
HELD_OBJECT_Y_M = 0.7 + CAPSULE_RADIUS + 0.03  # the 6 cm cube touches the left tool's capsule


def to_camera(p_base) -> np.ndarray:
    return T_CAMERA_BASE[:3, :3] @ np.asarray(p_base, dtype=float) + T_CAMERA_BASE[:3, 3]


def joints(robot) -> np.ndarray:
    """The left arm yawed by 90°: it reaches sideways (base +y) across the camera's view; the
    right arm points at the camera."""
    q = np.zeros(len(robot.joint_names))
    q[robot.joint_names.index("left_j1")] = np.pi / 2
    return q


def scene(
    robot,
    gap_m: float = 0.10,
    with_object: bool = True,
    with_obstacle: bool = True,
    object_centre_y_m: float = HELD_OBJECT_Y_M,
):
    """(AnalyticScene, skeleton) at `joints(robot)`: the obstacle's surface is `gap_m` above the
    surface of the left upper arm (link2 -> link3, base (0, 0.2..0.5, 0.8)); the object is a 6 cm
    cube at the left tool (which ends at base (0, 0.7, 0.8)), centred at base y = `object_centre_y_m`:
    by default held, touching the cap of the tool's capsule."""
    skeleton = robot.skeleton.compute(joints(robot), T_CAMERA_BASE)
    obstacles = []
    if with_obstacle:
        centre = [0.0, 0.35, 0.8 + CAPSULE_RADIUS + gap_m + OBSTACLE_RADIUS]
        obstacles.append(Sphere(to_camera(centre), OBSTACLE_RADIUS))
    objects = (
        [Box(to_camera([0.0, object_centre_y_m, 0.8]), T_CAMERA_BASE[:3, :3], np.full(3, 0.03))] if with_object else []
    )
    wall = Plane(to_camera([-1.0, 0, 0]), T_CAMERA_BASE[:3, :3] @ np.array([1.0, 0, 0]))
    return AnalyticScene(robot_capsules(skeleton, CAPSULE_RADIUS), obstacles, objects, wall), skeleton


def rendered(robot, camera, **kwargs):
    s, skeleton = scene(robot, **kwargs)
    return s, skeleton, render(s, camera)
