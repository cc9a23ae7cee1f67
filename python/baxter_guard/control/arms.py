"""The avoidance controller on a perceived scene: one ArmController per arm built from the robot's
own model, and the perceived collision pair as the controller's Obstacle (base frame)."""

from __future__ import annotations

import numpy as np

from ..camera import transform_points
from ..config import AvoidanceConfig
from ..result import ARMS, FrameResult
from ..robot import Robot
from ..skeleton import load_skeleton_spec
from .arm import ArmController, Obstacle


def arm_joint_names(robot: Robot, end_effector: str) -> list[str]:
    """The moving joints on the chain from the root to `end_effector`, root first."""
    model = robot.pinocchio.model
    if not model.existFrame(end_effector):
        raise ValueError(f"the robot has no end-effector frame {end_effector!r}")
    parent = model.frames[model.getFrameId(end_effector)].parentJoint
    names = [model.names[j] for j in model.supports[parent] if j > 0]
    return [n for n in names if n in robot.joint_names]


def arm_controllers(robot: Robot, config: AvoidanceConfig, dt: float) -> dict[str, ArmController]:
    """One controller per arm holding that arm's end effector (skeleton definition) in place."""
    spec = load_skeleton_spec(robot.skeleton_path)
    controllers = {}
    for arm in ARMS:
        end_effector = getattr(spec.end_effectors, arm).frame
        controllers[arm] = ArmController(robot, arm_joint_names(robot, end_effector), end_effector, config, dt)
    return controllers


def arm_obstacle(robot: Robot, result: FrameResult, arm: str, T_base_camera: np.ndarray) -> Obstacle | None:
    """The filtered collision pair (eq. 13) of `arm` in the base frame, attached to the link of the
    arm's movable skeleton segment nearest the robot point (the perception's `segment`), with the
    perception's closing speed (0 when it has none); None without an obstacle."""
    a = result.arms[arm]
    if a.distance is None:
        return None
    closing_speed_mps = 0.0 if a.closing_speed_mps is None else float(a.closing_speed_mps)
    return Obstacle(
        transform_points(T_base_camera, a.p_robot_camera),
        transform_points(T_base_camera, a.p_obstacle_camera),
        robot.skeleton.segment_start_frames[a.segment],
        closing_speed_mps,
    )
