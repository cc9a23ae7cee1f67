"""The avoidance controller on a perceived scene: one ArmController per arm built from the robot's
own model, and the perceived collision pair as the controller's Obstacle (base frame)."""

from __future__ import annotations

import numpy as np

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


def arm_obstacle(
    robot: Robot, result: FrameResult, arm: str, q: np.ndarray, T_base_camera: np.ndarray
) -> Obstacle | None:
    """The filtered collision pair (eq. 13) of `arm` in the base frame, attached to the movable
    link of that arm nearest the robot point, with the perception's closing speed (0 when it has
    none); None without an obstacle."""
    a = result.arms[arm]
    if a.distance is None:
        return None
    R, p = T_base_camera[:3, :3], T_base_camera[:3, 3]
    p_robot, p_obstacle = R @ a.p_robot_camera + p, R @ a.p_obstacle_camera + p
    skeleton = robot.skeleton.compute(q)  # no camera transform: segment endpoints in the base frame
    arm_id = 1 + ARMS.index(arm)  # SkeletonFrame.segment_arm: 0 body, 1 left, 2 right
    ids = np.flatnonzero((skeleton.segment_arm == arm_id) & skeleton.segment_movable)
    start, end = skeleton.segment_start_camera[ids], skeleton.segment_end_camera[ids]
    axis = end - start
    s = np.clip(
        np.einsum("ij,ij->i", p_robot - start, axis) / np.maximum(np.einsum("ij,ij->i", axis, axis), 1e-12), 0, 1
    )
    nearest = ids[np.argmin(np.linalg.norm(p_robot - (start + s[:, None] * axis), axis=1))]
    closing_speed_mps = 0.0 if a.closing_speed_mps is None else float(a.closing_speed_mps)
    return Obstacle(p_robot, p_obstacle, robot.skeleton.segment_start_frames[nearest], closing_speed_mps)
