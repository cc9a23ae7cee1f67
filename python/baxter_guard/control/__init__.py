"""The avoidance control law (paper §4, eq. 14-20): pure equations and the per-arm controller."""

from .arm import ArmCommand, ArmController, Obstacle
from .law import (
    avoidance_velocity,
    blend_weight,
    control_law,
    damped_pinv,
    lead_distance_m,
    null_space_projector,
    null_space_term,
    restoring_velocity,
    task_velocity,
)
from .limits import limit_joint_velocity

__all__ = [
    "ArmCommand",
    "ArmController",
    "Obstacle",
    "avoidance_velocity",
    "blend_weight",
    "control_law",
    "damped_pinv",
    "lead_distance_m",
    "limit_joint_velocity",
    "null_space_projector",
    "null_space_term",
    "restoring_velocity",
    "task_velocity",
]
