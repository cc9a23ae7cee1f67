"""Positions and Jacobians of points on one arm from Pinocchio, in the robot base frame."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def skew(v: np.ndarray) -> np.ndarray:
    """[v]× with [v]× w = v × w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class ArmJacobians:
    """Kinematics of one arm at a Pinocchio configuration: frame positions and the linear
    Jacobians (3, n) of points rigidly attached to frames, restricted to the arm's n velocity
    indices. `update(q)` must precede the queries."""

    def __init__(self, model, velocity_indices: np.ndarray):
        self.model = model
        self.data = model.createData()
        self.velocity_indices = np.asarray(velocity_indices, dtype=np.int64)

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics and joint Jacobians for the full Pinocchio configuration q."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)

    def position(self, frame_id: int) -> np.ndarray:
        """Origin of the frame in the base frame (3,)."""
        return self.data.oMf[frame_id].translation.copy()

    def frame_jacobian(self, frame_id: int) -> np.ndarray:
        """Linear velocity Jacobian (3, n) of the frame origin, base axes (LOCAL_WORLD_ALIGNED)."""
        J = pin.getFrameJacobian(self.model, self.data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[:3, self.velocity_indices]

    def point_jacobian(self, frame_id: int, p_base: np.ndarray) -> np.ndarray:
        """Linear Jacobian (3, n) of the point p_base rigidly attached to the frame: the frame
        Jacobian shifted from its origin o to p, v_p = v_o + ω × (p − o) = J_v θ̇ − [p − o]× J_ω θ̇."""
        J = pin.getFrameJacobian(self.model, self.data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        J = J[:, self.velocity_indices]
        lever = np.asarray(p_base, dtype=np.float64) - self.data.oMf[frame_id].translation
        return J[:3] - skew(lever) @ J[3:]
