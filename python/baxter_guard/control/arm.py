"""The avoidance controller of one arm (paper §4, eq. 14-20) on the robot's Pinocchio model."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..config import AvoidanceConfig
from ..robot import PinocchioRobot, Robot
from .jacobian import ArmJacobians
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


class Obstacle(NamedTuple):
    """The collision pair of an arm (§3.5) in the base frame: p_cr on the robot, rigidly attached
    to frame `link` for the Jacobian J_o, and p_co on the obstacle; `closing_speed_mps` is how fast
    their distance shrinks (> 0 approaching), for the law's time-to-collision lead."""

    p_robot_base: np.ndarray
    p_obstacle_base: np.ndarray
    link: str
    closing_speed_mps: float = 0.0


@dataclass(frozen=True)
class ArmCommand:
    """One control step of one arm; joint vectors are (n,) in `joint_names` order."""

    joint_names: tuple[str, ...]
    joint_velocity: np.ndarray  # θ̇_d of eq. 18 within the joint limits: what to send
    joint_velocity_unlimited: np.ndarray  # θ̇_d of eq. 18 as the law gives it
    xdot_o_base: np.ndarray  # (3,) avoidance velocity ẋ_o (eq. 16); zeros without obstacle
    distance: float | None  # |p_cr − p_co|, None without obstacle
    lead_m: float  # how much nearer eq. 16 saw the obstacle: lead_time_s · max(0, closing speed); 0 without obstacle
    e_x_base: np.ndarray  # (3,) end-effector position error x_d − x
    z_o: np.ndarray  # eq. 19
    z_r: np.ndarray  # eq. 20
    alpha: float  # the blend of eq. 18 used this step
    q_parallel: np.ndarray  # the parallel system's joints (eq. 17, Fig. 12) that e_r was taken from


class ArmController:
    """Avoidance control of ONE arm (one controller per arm; the arms run independently).

    Task: the end-effector frame's 3-D position, so ẋ_e of eq. 14 is its linear velocity and J_e
    the (3, n) linear Jacobian; the paper's Baxter experiments hold the hand position, and a 7-joint
    arm then keeps a 4-D null space for avoidance. x_d is fixed at `reset` unless `set_target` moves it.

    Parallel system (eq. 17, Fig. 12): the same arm simulated without obstacles, i.e. pure tracking
    θ̇ = J_e†(ẋ_d + K_e e_x) (eq. 15 with z = 0) under the same limits, integrated with dt every step.

    Restoring (eq. 17, 20): e_r = q_parallel − q over the arm's n joints, J_r = I, ẋ_r = K_r e_r. The
    paper's e_r = [e_r1 e_r2 e_r3]ᵀ "position errors of the joints" reads as a 3-D quantity; any
    3-D error (e.g. of the elbow point) leaves part of the arm's 4-D self-motion free, so after
    avoidance the arm could settle in a pose that matches the hand and that point but not the
    parallel system (wrist and elbow rolled). The joint-space error vanishes only at the parallel
    system's pose, and since the parallel system holds the same end-effector target, e_r lies
    (to first order) in the null space of J_e where the law can remove it without disturbing the task.

    Lead (eq. 16): the law sees the distance predicted config.lead_time_s ahead at the obstacle's
    closing speed, d − lead_time_s · max(0, closing_speed_mps) (`law.lead_distance_m`), so a fast
    approach gets the avoidance speed earlier, while the arm, at most v_max fast, still has the time
    to open a gap; a static or receding obstacle is seen at its distance. lead_time_s = 0 is the
    paper's law.

    Blend α (eq. 18): config.blend while an obstacle is inside d_o (ẋ_o ≠ 0), 0 otherwise. Without
    an obstacle z_o = 0, and a constant α would only scale the restoring term of eq. 20, designed to
    realise ẋ_r exactly, down by (1 − α). While avoiding, the collision point moves away at about
    α·|ẋ_o| (eq. 19 realises ẋ_o, eq. 20 pulls back with the rest), so α sets how fast the arm opens
    a gap to a rushing obstacle, and the gate keeps a high α from slowing the return afterwards.

    Damping: J_e† of the task term is damped (config.damping, eq. 15); the null-space projector
    N = I − J_e⁺J_e uses the exact pseudo-inverse so the avoidance and restoring terms never move
    the end-effector (J_e N = 0). The rows of eq. 19/20 are inverted exactly: their size scales with
    ẋ, and a fixed damping there would stall the restoring as e_r → 0.
    """

    def __init__(
        self,
        robot: PinocchioRobot | Robot,
        joint_names: Sequence[str],
        end_effector: str,
        config: AvoidanceConfig,
        dt: float,
    ):
        pinocchio = robot.pinocchio if isinstance(robot, Robot) else robot
        self.robot_joint_names: list[str] = list(robot.joint_names)  # order of the q given to reset/step
        self._pinocchio = pinocchio
        model = pinocchio.model
        self.joint_names = tuple(joint_names)
        if not self.joint_names:
            raise ValueError("joint_names is empty")
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError(f"joint_names has duplicates: {list(self.joint_names)}")
        unknown = [name for name in self.joint_names if name not in pinocchio.joint_names]
        if unknown:
            raise ValueError(f"unknown joints {unknown}; the robot has {pinocchio.joint_names}")
        joints = [model.joints[model.getJointId(name)] for name in self.joint_names]
        self._q_indices = np.array([joint.idx_q for joint in joints], dtype=np.int64)
        v_indices = np.array([joint.idx_v for joint in joints], dtype=np.int64)
        self.end_effector = end_effector
        self._ee_frame = self._frame_id(end_effector, "end_effector")
        if not np.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.config = config
        self.dt = float(dt)
        self.lower = np.asarray(model.lowerPositionLimit)[self._q_indices].copy()
        self.upper = np.asarray(model.upperPositionLimit)[self._q_indices].copy()
        self.velocity_limit = np.asarray(model.velocityLimit)[v_indices].copy()
        self._real = ArmJacobians(model, v_indices)
        self._parallel = ArmJacobians(model, v_indices)
        self._x_d_base: np.ndarray | None = None
        self._xdot_d_base = np.zeros(3)
        self._q_parallel: np.ndarray | None = None

    def _frame_id(self, name: str, what: str) -> int:
        model = self._pinocchio.model
        if not isinstance(name, str) or not model.existFrame(name):
            raise ValueError(f"{what}: the robot has no frame {name!r}")
        return model.getFrameId(name)

    def _q_full(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from a robot joint vector (robot_joint_names order), checked."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (len(self.robot_joint_names),):
            raise ValueError(f"q must have shape ({len(self.robot_joint_names)},) in robot joint order, got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"q has non-finite entries: {q}")
        return self._pinocchio.q_from(self.robot_joint_names, q)

    def _vector3(self, name: str, value) -> np.ndarray:
        array = np.asarray(value, dtype=np.float64)
        if array.shape != (3,) or not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be a finite (3,) vector, got {array!r}")
        return array.copy()

    def end_effector_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x (3,), J_e (3, n)): end-effector position and linear Jacobian (eq. 14), base frame."""
        self._real.update(self._q_full(q))
        return self._real.position(self._ee_frame), self._real.frame_jacobian(self._ee_frame)

    def point_jacobian(self, q: np.ndarray, p_base: np.ndarray, link: str) -> np.ndarray:
        """J_o (3, n): the linear Jacobian of the base-frame point p_base rigidly attached to `link`."""
        frame = self._frame_id(link, "link")
        self._real.update(self._q_full(q))
        return self._real.point_jacobian(frame, self._vector3("p_base", p_base))

    def reset(self, q: np.ndarray) -> None:
        """Hold the current end-effector position (x_d = x(q), ẋ_d = 0) and start the parallel
        system at q. q is the full robot joint vector."""
        q_full = self._q_full(q)
        self._real.update(q_full)
        self._x_d_base = self._real.position(self._ee_frame)
        self._xdot_d_base = np.zeros(3)
        self._q_parallel = q_full[self._q_indices].copy()

    def set_target(self, x_d_base: np.ndarray, xdot_d_base: np.ndarray | None = None) -> None:
        """A new end-effector target x_d and its velocity ẋ_d (default 0), base frame; the
        parallel system tracks it too."""
        if self._q_parallel is None:
            raise RuntimeError("ArmController.set_target before reset")
        self._x_d_base = self._vector3("x_d_base", x_d_base)
        self._xdot_d_base = np.zeros(3) if xdot_d_base is None else self._vector3("xdot_d_base", xdot_d_base)

    @property
    def target_base(self) -> np.ndarray | None:
        return None if self._x_d_base is None else self._x_d_base.copy()

    @property
    def q_parallel(self) -> np.ndarray | None:
        return None if self._q_parallel is None else self._q_parallel.copy()

    def _limit(self, theta_dot: np.ndarray, q_arm: np.ndarray) -> np.ndarray:
        return limit_joint_velocity(theta_dot, q_arm, self.lower, self.upper, self.velocity_limit, self.dt)

    def _advance_parallel(self, q_full: np.ndarray) -> None:
        """One dt of the parallel system: pure tracking, eq. 15 with z = 0; the other joints of
        the robot (not this arm's) are taken from the real robot."""
        q_parallel_full = q_full.copy()
        q_parallel_full[self._q_indices] = self._q_parallel
        self._parallel.update(q_parallel_full)
        e_x = self._x_d_base - self._parallel.position(self._ee_frame)
        Je_pinv = damped_pinv(self._parallel.frame_jacobian(self._ee_frame), self.config.damping)
        theta_dot = Je_pinv @ task_velocity(self._xdot_d_base, e_x, self.config.task_gain)
        theta_dot = self._limit(theta_dot, self._q_parallel)
        self._q_parallel = self._q_parallel + self.dt * theta_dot

    def step(self, q: np.ndarray, obstacle: Obstacle | tuple | None = None) -> ArmCommand:
        """θ̇_d (eq. 18) for the full robot joint vector q and the arm's collision pair (or None),
        then one dt of the parallel system."""
        if self._q_parallel is None:
            raise RuntimeError("ArmController.step before reset")
        cfg = self.config
        q_full = self._q_full(q)
        q_arm = q_full[self._q_indices]
        self._real.update(q_full)
        J_e = self._real.frame_jacobian(self._ee_frame)
        Je_pinv = damped_pinv(J_e, cfg.damping)
        N = null_space_projector(J_e)
        e_x = self._x_d_base - self._real.position(self._ee_frame)
        xdot_e = task_velocity(self._xdot_d_base, e_x, cfg.task_gain)
        n = len(self.joint_names)

        xdot_o, distance, lead_m, z_o = np.zeros(3), None, 0.0, np.zeros(n)
        if obstacle is not None:
            if len(obstacle) not in (3, 4):
                raise ValueError(
                    f"obstacle must be (p_robot_base, p_obstacle_base, link[, closing_speed_mps]), got {obstacle!r}"
                )
            p_robot_base = self._vector3("obstacle p_robot_base", obstacle[0])
            p_obstacle_base = self._vector3("obstacle p_obstacle_base", obstacle[1])
            frame = self._frame_id(obstacle[2], "obstacle link")
            closing_speed_mps = float(obstacle[3]) if len(obstacle) == 4 else 0.0
            distance = float(np.linalg.norm(p_robot_base - p_obstacle_base))
            lead_m = lead_distance_m(closing_speed_mps, cfg.lead_time_s)
            xdot_o = avoidance_velocity(
                p_robot_base, p_obstacle_base, cfg.start_distance_m, cfg.critical_distance_m, cfg.max_speed, lead_m
            )  # eq. 16 with the lead
            J_o = self._real.point_jacobian(frame, p_robot_base)
            z_o = null_space_term(xdot_o, J_o, N, Je_pinv, xdot_e)  # eq. 19

        xdot_r = restoring_velocity(self._q_parallel - q_arm, cfg.restore_gain)  # eq. 17, e_r in joint space
        z_r = null_space_term(xdot_r, np.eye(n), N, Je_pinv, xdot_e)  # eq. 20, J_r = I
        alpha = blend_weight(xdot_o, cfg.blend)
        theta_dot = control_law(Je_pinv, N, self._xdot_d_base, e_x, cfg.task_gain, z_o, z_r, alpha)  # eq. 18
        command = ArmCommand(
            joint_names=self.joint_names,
            joint_velocity=self._limit(theta_dot, q_arm),
            joint_velocity_unlimited=theta_dot,
            xdot_o_base=xdot_o,
            distance=distance,
            lead_m=lead_m,
            e_x_base=e_x,
            z_o=z_o,
            z_r=z_r,
            alpha=alpha,
            q_parallel=self._q_parallel.copy(),
        )
        self._advance_parallel(q_full)
        return command
