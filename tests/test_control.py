"""The avoidance control law (paper §4, eq. 14-20): the pure equations on small synthetic matrices,
the one-arm controller on the real Baxter at the ready pose, and a kinematic closed loop."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from baxter_guard.config import AvoidanceConfig
from baxter_guard.control import (
    ArmController,
    Obstacle,
    avoidance_velocity,
    blend_weight,
    control_law,
    damped_pinv,
    lead_distance_m,
    limit_joint_velocity,
    null_space_projector,
    null_space_term,
    restoring_velocity,
    task_velocity,
)
from baxter_guard.sim.poses import baxter_ready

LEFT_ARM = [f"left_{joint}" for joint in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")]
DT = 0.01  # 100 Hz
FOREARM = "left_upper_forearm"


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.fixture(scope="module")
def q_ready(baxter):
    return baxter_ready(baxter.joint_names)


def left_controller(baxter, **config) -> ArmController:
    return ArmController(baxter, LEFT_ARM, "left_gripper", AvoidanceConfig(**config), DT)


def arm_indices(baxter) -> list[int]:
    return [baxter.joint_names.index(name) for name in LEFT_ARM]


def forearm_point(baxter, q) -> np.ndarray:
    """Base-frame midpoint of the left forearm (upper_forearm to lower_forearm origins) at q."""
    robot = baxter.pinocchio
    q_pin = robot.q_from(baxter.joint_names, q)
    return 0.5 * (robot.frame_pose(FOREARM, q_pin)[:3, 3] + robot.frame_pose("left_lower_forearm", q_pin)[:3, 3])


# --- eq. 15: pseudo-inverse and null-space projector ---------------------------------------------


def test_damped_pinv_is_the_right_inverse_without_damping_and_bounded_with_it(rng):
    J = rng.normal(size=(3, 7))
    np.testing.assert_allclose(damped_pinv(J, 0.0), J.T @ np.linalg.inv(J @ J.T), atol=1e-12)
    np.testing.assert_allclose(J @ damped_pinv(J, 0.0), np.eye(3), atol=1e-12)
    lam = 0.1
    np.testing.assert_allclose(damped_pinv(J, lam), J.T @ np.linalg.inv(J @ J.T + lam**2 * np.eye(3)), atol=1e-12)
    singular = np.array([[1.0, 0, 0], [2.0, 0, 0]])  # rank 1
    assert np.linalg.norm(damped_pinv(singular, lam), 2) <= 1 / (2 * lam) + 1e-12
    with pytest.raises(ValueError, match="singular"):
        damped_pinv(singular, 0.0)
    with pytest.raises(ValueError, match="damping"):
        damped_pinv(J, -1.0)
    with pytest.raises(ValueError, match="J has non-finite"):
        damped_pinv(np.full((3, 7), np.nan), 0.1)


def test_null_space_projector_is_an_orthogonal_projector_onto_the_null_space(rng):
    for J in (rng.normal(size=(3, 7)), np.vstack([rng.normal(size=(2, 7))] * 2)):  # full rank, rank 2
        N = null_space_projector(J)
        rank = np.linalg.matrix_rank(J)
        np.testing.assert_allclose(J @ N, 0.0, atol=1e-12)
        np.testing.assert_allclose(N @ N, N, atol=1e-12)
        np.testing.assert_allclose(N, N.T, atol=1e-12)
        assert np.trace(N) == pytest.approx(7 - rank, abs=1e-12)
        np.testing.assert_allclose(N, np.eye(7) - np.linalg.pinv(J) @ J, atol=1e-12)


# --- eq. 16: avoidance velocity -----------------------------------------------------------------

D_O, D_C, V_MAX = 0.25, 0.08, 0.3


def test_avoidance_velocity_is_zero_at_and_beyond_d_o():
    p_obstacle = np.array([0.5, 0.2, 0.1])
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    for d in (D_O + 1e-12, 0.3, 2.0):
        np.testing.assert_array_equal(avoidance_velocity(p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX), 0.0)
    np.testing.assert_array_equal(avoidance_velocity(np.array([0.0, D_O, 0.0]), np.zeros(3), D_O, D_C, V_MAX), 0.0)


def test_avoidance_velocity_ramps_linearly_between_d_c_and_d_o():
    p_obstacle = np.array([0.5, 0.2, 0.1])
    direction = np.array([2.0, -1.0, 2.0]) / 3.0  # unit, from the obstacle to the robot
    for d in (0.09, 0.12, 0.165, 0.2, 0.249):
        xdot_o = avoidance_velocity(p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX)
        np.testing.assert_allclose(xdot_o, (D_O - d) / (D_O - D_C) * V_MAX * direction, atol=1e-12)
    midway = avoidance_velocity(p_obstacle + 0.165 * direction, p_obstacle, D_O, D_C, V_MAX)
    assert np.linalg.norm(midway) == pytest.approx(V_MAX / 2, abs=1e-12)


def test_avoidance_velocity_is_v_max_at_and_below_d_c():
    p_obstacle = np.array([0.5, 0.2, 0.1])
    direction = np.array([0.0, 0.6, -0.8])
    for d in (D_C, 0.05, 1e-6):
        np.testing.assert_allclose(
            avoidance_velocity(p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX), V_MAX * direction, atol=1e-12
        )
    with pytest.raises(ValueError, match="coincide"):
        avoidance_velocity(p_obstacle, p_obstacle, D_O, D_C, V_MAX)
    with pytest.raises(ValueError, match="d_c < d_o"):
        avoidance_velocity(p_obstacle + direction, p_obstacle, 0.1, 0.2, V_MAX)
    with pytest.raises(ValueError, match="p_robot"):
        avoidance_velocity(np.zeros(2), p_obstacle, D_O, D_C, V_MAX)


def test_the_lead_is_eq_16_at_the_distance_predicted_ahead():
    """An obstacle closing at v is seen lead_time·v nearer: eq. 16's speed at d − lead_time·v, along
    the true direction; beyond d_o it already starts, below d_c it is v_max. A static or receding
    obstacle (v ≤ 0) gets no lead: the paper's law."""
    p_obstacle = np.array([0.5, 0.2, 0.1])
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    lead_time = 0.3
    for closing in (0.2, 0.6, 1.0):
        lead = lead_distance_m(closing, lead_time)
        assert lead == pytest.approx(lead_time * closing, abs=1e-15)
        for d in (0.1, 0.2, 0.3, 0.4):
            seen = d - lead_time * closing
            expected = 0.0 if seen >= D_O else V_MAX if seen <= D_C else (D_O - seen) / (D_O - D_C) * V_MAX
            xdot_o = avoidance_velocity(p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX, lead)
            np.testing.assert_allclose(xdot_o, expected * direction, atol=1e-12)
    # 0.6 m/s, 0.3 s ahead: 0.18 m nearer, so 0.30 m reads as 0.12 m and 0.2 m as 0.02 m (< d_c)
    xdot_o = avoidance_velocity(p_obstacle + 0.3 * direction, p_obstacle, D_O, D_C, V_MAX, lead_distance_m(0.6, 0.3))
    assert np.linalg.norm(xdot_o) == pytest.approx((0.25 - 0.12) / 0.17 * 0.3, abs=1e-12)
    for receding in (0.0, -0.5):
        assert lead_distance_m(receding, lead_time) == 0.0
        for d in (0.1, 0.2, 0.3):
            np.testing.assert_array_equal(
                avoidance_velocity(
                    p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX, lead_distance_m(receding, lead_time)
                ),
                avoidance_velocity(p_obstacle + d * direction, p_obstacle, D_O, D_C, V_MAX),
            )
    assert lead_distance_m(0.6, 0.0) == 0.0  # lead_time 0: the paper's law
    with pytest.raises(ValueError, match="lead_time_s"):
        lead_distance_m(0.6, -0.1)
    with pytest.raises(ValueError, match="closing_speed_mps"):
        lead_distance_m(np.nan, 0.3)
    with pytest.raises(ValueError, match="lead_m"):
        avoidance_velocity(p_obstacle + 0.1 * direction, p_obstacle, D_O, D_C, V_MAX, -0.01)


def test_controller_applies_the_lead_of_the_obstacles_closing_speed(baxter, q_ready):
    """The controller's eq. 16 sees d − lead_time_s·max(0, closing speed): an obstacle 0.30 m away
    (beyond d_o) closing at 0.5 m/s with a 0.2 s lead is avoided at the speed of 0.20 m; receding
    at 0.5 m/s, or with lead_time_s = 0, it is not avoided."""
    p_robot = forearm_point(baxter, q_ready)
    direction = np.array([0.0, 0.6, 0.8])  # from the obstacle to the robot
    p_obstacle = p_robot - 0.30 * direction
    for lead_time, closing, seen in ((0.2, 0.5, 0.20), (0.2, -0.5, 0.30), (0.0, 0.5, 0.30)):
        controller = left_controller(baxter, lead_time_s=lead_time)
        controller.reset(q_ready)
        command = controller.step(q_ready, Obstacle(p_robot, p_obstacle, FOREARM, closing))
        assert command.distance == pytest.approx(0.30, abs=1e-12)
        assert command.lead_m == pytest.approx(0.30 - seen, abs=1e-12)
        speed = max(0.0, (D_O - seen) / (D_O - D_C) * V_MAX)
        np.testing.assert_allclose(command.xdot_o_base, speed * direction, atol=1e-12)
        assert command.alpha == (0.75 if speed > 0 else 0.0)  # the default blend while avoiding


# --- eq. 17, 19, 20, 18 on synthetic matrices ---------------------------------------------------


def test_restoring_velocity_scalar_and_matrix_gain():
    e_r = np.array([0.1, -0.2, 0.3])
    np.testing.assert_allclose(restoring_velocity(e_r, 2.0), 2.0 * e_r)
    K = np.diag([1.0, 2.0, 3.0])
    np.testing.assert_allclose(restoring_velocity(e_r, K), [0.1, -0.4, 0.9])
    with pytest.raises(ValueError, match="positive definite"):
        restoring_velocity(e_r, -K)
    with pytest.raises(ValueError, match="K_r must be > 0"):
        restoring_velocity(e_r, 0.0)


def test_null_space_term_realises_the_task_point_velocity_along_xdot(rng):
    J_e, J_o = rng.normal(size=(3, 7)), rng.normal(size=(3, 7))
    Je_pinv, N = damped_pinv(J_e, 0.05), null_space_projector(J_e)
    xdot_e, xdot_o = rng.normal(size=3), rng.normal(size=3)
    z = null_space_term(xdot_o, J_o, N, Je_pinv, xdot_e)
    theta_dot = Je_pinv @ xdot_e + N @ z
    assert xdot_o @ J_o @ theta_dot == pytest.approx(xdot_o @ xdot_o, abs=1e-12)
    np.testing.assert_allclose(N @ z, z, atol=1e-12)  # z is a null-space motion
    np.testing.assert_array_equal(null_space_term(np.zeros(3), J_o, N, Je_pinv, xdot_e), 0.0)
    # a task point moved only through J_e has no null-space lever: the row ẋᵀJ_eN vanishes
    np.testing.assert_array_equal(null_space_term(xdot_o, J_e, N, Je_pinv, xdot_e), 0.0)
    with pytest.raises(ValueError, match="J_task must have shape"):
        null_space_term(xdot_o, J_o[:, :6], N, Je_pinv, xdot_e)


def test_control_law_is_eq_18_and_keeps_the_end_effector_velocity(rng):
    J_e = rng.normal(size=(3, 7))
    Je_pinv, N = damped_pinv(J_e, 0.0), null_space_projector(J_e)
    xdot_d, e_x, z_o, z_r = rng.normal(size=3), rng.normal(size=3), rng.normal(size=7), rng.normal(size=7)
    theta_dot = control_law(Je_pinv, N, xdot_d, e_x, 2.0, z_o, z_r, 0.3)
    np.testing.assert_allclose(theta_dot, Je_pinv @ (xdot_d + 2.0 * e_x) + N @ (0.3 * z_o + 0.7 * z_r), atol=1e-12)
    np.testing.assert_allclose(J_e @ theta_dot, xdot_d + 2.0 * e_x, atol=1e-12)
    np.testing.assert_allclose(task_velocity(xdot_d, e_x, np.diag([1.0, 2.0, 3.0])), xdot_d + [1, 2, 3] * e_x)
    with pytest.raises(ValueError, match="alpha"):
        control_law(Je_pinv, N, xdot_d, e_x, 2.0, z_o, z_r, 1.5)


def test_blend_weight_is_the_blend_only_while_avoiding():
    for blend in (0.0, 0.3, 0.75, 1.0):
        assert blend_weight(np.array([0.0, 1e-9, 0.0]), blend) == blend
        assert blend_weight(np.array([0.1, -0.2, 0.05]), blend) == blend
        assert blend_weight(np.zeros(3), blend) == 0.0
    with pytest.raises(ValueError, match="blend must be in \\[0, 1\\], got 1.5"):
        blend_weight(np.ones(3), 1.5)
    with pytest.raises(ValueError, match="xdot_o"):
        blend_weight(np.ones(2), 0.5)


def test_controller_blends_z_o_and_z_r_while_avoiding_and_restores_in_full_otherwise(baxter, q_ready):
    """Eq. 18 with the arm off its parallel system (e_r ≠ 0): with an obstacle inside d_o the
    null-space part is exactly N[α z_o + (1 − α) z_r], α = blend; with the obstacle beyond d_o
    (ẋ_o = 0, z_o = 0), or none, it is exactly N z_r, the restoring term in full."""
    blend = 0.75
    controller = left_controller(baxter, blend=blend)
    controller.reset(q_ready)
    idx = arm_indices(baxter)
    q = q_ready.copy()
    _, J_e = controller.end_effector_jacobian(q_ready)
    N_ready = null_space_projector(J_e)
    q[idx] += N_ready @ np.array([0.1, -0.05, 0.08, 0.0, 0.05, -0.1, 0.02])  # a self-motion away from the pose
    _, J_e = controller.end_effector_jacobian(q)
    Je_pinv, N = damped_pinv(J_e, 0.01), null_space_projector(J_e)
    p_robot = forearm_point(baxter, q)
    direction = np.array([0.0, 0.6, 0.8])
    cases = (
        (Obstacle(p_robot, p_robot - 0.15 * direction, FOREARM), blend),  # inside d_o: avoiding
        (Obstacle(p_robot, p_robot - 0.40 * direction, FOREARM), 0.0),  # beyond d_o
        (None, 0.0),
    )
    for obstacle, alpha in cases:
        command = controller.step(q, obstacle)
        controller.reset(q_ready)  # the parallel system back at the ready pose: the same e_r each case
        assert command.alpha == alpha
        assert np.linalg.norm(command.z_r) > 0.05
        if alpha:
            assert np.linalg.norm(command.xdot_o_base) > 0 and np.linalg.norm(command.z_o) > 0.05
        else:
            np.testing.assert_array_equal(command.z_o, 0.0)
        task = Je_pinv @ (2.0 * command.e_x_base)
        np.testing.assert_allclose(
            command.joint_velocity_unlimited,
            task + N @ (alpha * command.z_o + (1 - alpha) * command.z_r),
            rtol=0,
            atol=1e-12,
        )
        if not alpha:
            np.testing.assert_allclose(command.joint_velocity_unlimited, task + N @ command.z_r, rtol=0, atol=1e-12)
            # eq. 20 in full: the joints move along e_r at the asked speed K_r |e_r| (J_r = I)
            e_r = q_ready[idx] - q[idx]
            assert e_r @ command.joint_velocity_unlimited == pytest.approx(e_r @ e_r, rel=1e-9)


# --- joint limits -------------------------------------------------------------------------------


def test_velocity_limits_scale_the_command_uniformly():
    limit = np.array([1.5, 1.5, 4.0])
    theta_dot = np.array([3.0, -0.6, 2.0])  # twice the first limit
    limited = limit_joint_velocity(theta_dot, np.zeros(3), -np.full(3, 3.0), np.full(3, 3.0), limit, DT)
    np.testing.assert_allclose(limited, theta_dot / 2.0, atol=1e-15)
    assert np.max(np.abs(limited) / limit) == pytest.approx(1.0, abs=1e-15)
    inside = np.array([1.0, -1.0, 3.9])
    unchanged = limit_joint_velocity(inside, np.zeros(3), -np.full(3, 3.0), np.full(3, 3.0), limit, DT)
    np.testing.assert_array_equal(unchanged, inside)


def test_position_limits_zero_only_the_crossing_component():
    lower, upper, limit = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0]), np.full(3, 2.0)
    q = np.array([1.0, -1.0, 0.995])  # at the upper limit, at the lower limit, 5 mrad below the upper
    theta_dot = np.array([0.5, 0.5, 1.0])  # joint 2 would cross in dt (0.995 + 0.01 > 1)
    np.testing.assert_array_equal(limit_joint_velocity(theta_dot, q, lower, upper, limit, DT), [0.0, 0.5, 0.0])
    np.testing.assert_array_equal(limit_joint_velocity(-theta_dot, q, lower, upper, limit, DT), [-0.5, 0.0, -1.0])
    with pytest.raises(ValueError, match="q must have shape"):
        limit_joint_velocity(theta_dot, q[:2], lower, upper, limit, DT)


def test_controller_scales_a_fast_command_to_the_urdf_velocity_limits(baxter, q_ready):
    controller = left_controller(baxter, max_speed=5.0, blend=1.0)
    controller.reset(q_ready)
    np.testing.assert_array_equal(controller.velocity_limit, [1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0])
    p_robot = forearm_point(baxter, q_ready)
    command = controller.step(q_ready, Obstacle(p_robot, p_robot + [0.0, 0.0, 0.05], FOREARM))  # d < d_c
    ratio = np.abs(command.joint_velocity_unlimited) / controller.velocity_limit
    assert ratio.max() > 1.0
    np.testing.assert_allclose(command.joint_velocity, command.joint_velocity_unlimited / ratio.max(), atol=1e-12)


def test_controller_zeroes_the_joint_at_its_position_limit(baxter, q_ready):
    w1 = LEFT_ARM.index("left_w1")
    q = q_ready.copy()
    q[baxter.joint_names.index("left_w1")] = 2.094  # the URDF's upper limit
    controller = left_controller(baxter)
    assert controller.upper[w1] == pytest.approx(2.094)
    controller.reset(q)
    _, J_e = controller.end_effector_jacobian(q)
    # a target where w1 alone would take the hand: J_e†J_e is positive semidefinite, so θ̇_w1 > 0
    controller.set_target(controller.target_base + 0.01 * J_e[:, w1] / np.linalg.norm(J_e[:, w1]))
    command = controller.step(q)
    assert command.joint_velocity_unlimited[w1] > 1e-3
    assert command.joint_velocity[w1] == 0.0
    others = np.arange(7) != w1
    np.testing.assert_array_equal(command.joint_velocity[others], command.joint_velocity_unlimited[others])


# --- the controller on Baxter at the ready pose -------------------------------------------------


def test_without_obstacle_the_law_is_pure_tracking(baxter, q_ready):
    controller = left_controller(baxter)
    controller.reset(q_ready)
    model = baxter.pinocchio.model
    data, frame = model.createData(), model.getFrameId("left_gripper")
    q_pin = baxter.pinocchio.q_from(baxter.joint_names, q_ready)
    J_e = pin.computeFrameJacobian(model, data, q_pin, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, 1:8]
    x = data.oMf[frame].translation.copy()
    assert [model.joints[model.getJointId(name)].idx_v for name in LEFT_ARM] == list(range(1, 8))
    x_d, xdot_d = x + [0.01, -0.005, 0.008], np.array([0.02, 0.0, -0.01])
    controller.set_target(x_d, xdot_d)
    command = controller.step(q_ready)  # parallel system == real arm: e_r = 0
    expected = J_e.T @ np.linalg.inv(J_e @ J_e.T + 0.01**2 * np.eye(3)) @ (xdot_d + 2.0 * (x_d - x))
    np.testing.assert_allclose(command.joint_velocity, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(command.z_o, 0.0)
    np.testing.assert_array_equal(command.z_r, 0.0)
    assert command.distance is None and command.alpha == 0.0


def test_controller_takes_the_pinocchio_robot_and_its_joint_order(baxter, q_ready):
    from_robot, from_pinocchio = (
        left_controller(baxter),
        ArmController(baxter.pinocchio, LEFT_ARM, "left_gripper", AvoidanceConfig(), DT),
    )
    assert from_pinocchio.robot_joint_names == baxter.pinocchio.joint_names
    q_pin = baxter.pinocchio.q_from(baxter.joint_names, q_ready)
    for controller, q in ((from_robot, q_ready), (from_pinocchio, q_pin)):
        controller.reset(q)
        controller.set_target(controller.target_base + [0.0, 0.01, 0.0])
    np.testing.assert_array_equal(from_robot.step(q_ready).joint_velocity, from_pinocchio.step(q_pin).joint_velocity)


def test_null_space_terms_leave_the_end_effector_velocity_unchanged(baxter, q_ready, rng):
    controller = left_controller(baxter)
    controller.reset(q_ready)
    _, J_e = controller.end_effector_jacobian(q_ready)
    N = null_space_projector(J_e)
    for _ in range(5):
        np.testing.assert_allclose(J_e @ (N @ rng.normal(size=7)), 0.0, atol=1e-9)
    x_d = controller.target_base + [0.01, 0.0, -0.01]
    controller.set_target(x_d)
    p_robot = forearm_point(baxter, q_ready)
    command = controller.step(q_ready, Obstacle(p_robot, p_robot + [0.0, -0.15, 0.0], FOREARM))
    assert command.alpha == 0.75 and np.linalg.norm(command.z_o) > 0.1
    np.testing.assert_array_equal(command.joint_velocity, command.joint_velocity_unlimited)  # within limits
    Je_pinv = damped_pinv(J_e, 0.01)
    np.testing.assert_allclose(J_e @ command.joint_velocity, J_e @ Je_pinv @ (2.0 * command.e_x_base), atol=1e-9)


def test_eq_19_moves_the_collision_point_away_at_the_asked_speed(baxter, q_ready):
    controller = left_controller(baxter, blend=1.0, damping=0.0)  # z_o alone, exact J_e†
    controller.reset(q_ready)
    p_robot = forearm_point(baxter, q_ready)
    p_obstacle = p_robot + 0.15 * np.array([0.0, -0.6, 0.8])
    command = controller.step(q_ready, Obstacle(p_robot, p_obstacle, FOREARM))
    xdot_o = command.xdot_o_base
    assert command.distance == pytest.approx(0.15, abs=1e-12)
    np.testing.assert_allclose(np.linalg.norm(xdot_o), (0.25 - 0.15) / (0.25 - 0.08) * 0.3, atol=1e-12)
    J_o = controller.point_jacobian(q_ready, p_robot, FOREARM)
    _, J_e = controller.end_effector_jacobian(q_ready)
    # reachable: along ẋ_o the forearm point has a null-space lever (the elbow swings) of 0.12 m/rad
    direction = xdot_o / np.linalg.norm(xdot_o)
    assert np.linalg.norm(direction @ J_o @ null_space_projector(J_e)) > 0.1
    np.testing.assert_array_equal(command.joint_velocity, command.joint_velocity_unlimited)
    assert xdot_o @ J_o @ command.joint_velocity == pytest.approx(xdot_o @ xdot_o, abs=1e-9)


def test_collision_point_jacobian_matches_finite_differences(baxter, q_ready):
    controller = left_controller(baxter)
    robot = baxter.pinocchio
    q_pin = robot.q_from(baxter.joint_names, q_ready)
    T_base_link = robot.frame_pose(FOREARM, q_pin)
    p_link = np.array([0.03, -0.02, 0.12])  # a point on the forearm surface, link coordinates
    p_base = T_base_link[:3, :3] @ p_link + T_base_link[:3, 3]
    J_o = controller.point_jacobian(q_ready, p_base, FOREARM)
    h, J_fd = 1e-6, np.zeros((3, 7))
    for column, i in enumerate(arm_indices(baxter)):
        step = np.zeros_like(q_ready)
        step[i] = h
        ends = [robot.frame_pose(FOREARM, robot.q_from(baxter.joint_names, q_ready + sign * step)) for sign in (1, -1)]
        J_fd[:, column] = ((ends[0][:3, :3] - ends[1][:3, :3]) @ p_link + ends[0][:3, 3] - ends[1][:3, 3]) / (2 * h)
    np.testing.assert_allclose(J_o, J_fd, atol=1e-6)
    assert np.all(np.abs(J_o[:, 5:]) < 1e-12)  # w1, w2 come after the upper forearm


def test_parallel_system_is_the_arm_without_obstacles(baxter, q_ready):
    """Without obstacles the real arm runs the same law as its parallel system: they coincide while
    both reach a moved target (e_r = 0 all the way)."""
    controller = left_controller(baxter)
    controller.reset(q_ready)
    x_d = controller.target_base + [0.03, 0.02, -0.02]
    controller.set_target(x_d)
    q, idx = q_ready.copy(), arm_indices(baxter)
    for _ in range(300):  # 3 s
        command = controller.step(q)
        np.testing.assert_allclose(command.q_parallel, q[idx], atol=1e-12)
        q[idx] += DT * command.joint_velocity
    assert np.linalg.norm(command.e_x_base) < 1e-3


# --- closed loop, kinematic (no perception) -----------------------------------------------------


def test_closed_loop_forearm_avoids_a_fixed_obstacle_and_the_pose_is_restored(baxter, q_ready):
    """100 Hz, q integrated from the commanded velocities. An obstacle point 0.12 m beside the left
    forearm: for 3 s the forearm point moves away monotonically while the hand stays within 2 cm
    of its target. Then the obstacle is removed: after T = 5 s every joint is back within 1e-2 rad
    of the original pose (the parallel system's, which stayed there)."""
    controller = left_controller(baxter)
    controller.reset(q_ready)
    q, idx = q_ready.copy(), arm_indices(baxter)
    robot = baxter.pinocchio
    T_base_link = robot.frame_pose(FOREARM, robot.q_from(baxter.joint_names, q))
    p_robot_link = np.linalg.solve(T_base_link, np.append(forearm_point(baxter, q), 1.0))  # rigid on the forearm
    p_obstacle = forearm_point(baxter, q) + 0.12 * np.array([0.0, 0.0, 1.0])  # above the forearm
    distances, hand_errors = [], []
    for _ in range(300):
        p_robot = (robot.frame_pose(FOREARM, robot.q_from(baxter.joint_names, q)) @ p_robot_link)[:3]
        command = controller.step(q, Obstacle(p_robot, p_obstacle, FOREARM))
        distances.append(command.distance)
        hand_errors.append(np.linalg.norm(command.e_x_base))
        q[idx] += DT * command.joint_velocity
    assert distances[0] == pytest.approx(0.12, abs=1e-12)
    assert np.all(np.diff(distances) > -1e-9)
    assert distances[-1] > 0.21  # balances the restoring term inside d_o (alpha = 0.75: at 0.22 m)
    assert max(hand_errors) < 0.02
    np.testing.assert_allclose(controller.q_parallel, q_ready[idx], atol=1e-9)
    assert np.abs(q[idx] - q_ready[idx]).max() > 0.1
    for _ in range(500):  # T = 5 s without obstacle
        command = controller.step(q)
        q[idx] += DT * command.joint_velocity
    assert np.abs(q[idx] - q_ready[idx]).max() < 1e-2
    assert np.linalg.norm(command.e_x_base) < 1e-3


# --- bad input ----------------------------------------------------------------------------------


def test_bad_input_is_a_value_error_naming_it(baxter, q_ready):
    config = AvoidanceConfig()
    with pytest.raises(ValueError, match="unknown joints \\['left_elbow'\\]"):
        ArmController(baxter, ["left_s0", "left_elbow"], "left_gripper", config, DT)
    with pytest.raises(ValueError, match="no frame 'left_hand'"):
        ArmController(baxter, LEFT_ARM, "left_hand", config, DT)
    with pytest.raises(ValueError, match="dt"):
        ArmController(baxter, LEFT_ARM, "left_gripper", config, 0.0)
    controller = left_controller(baxter)
    with pytest.raises(RuntimeError, match="before reset"):
        controller.step(q_ready)
    with pytest.raises(ValueError, match="q must have shape \\(19,\\)"):
        controller.reset(q_ready[:14])
    q_nan = q_ready.copy()
    q_nan[3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        controller.reset(q_nan)
    controller.reset(q_ready)
    p = forearm_point(baxter, q_ready)
    with pytest.raises(ValueError, match="obstacle link: the robot has no frame 'forearm'"):
        controller.step(q_ready, Obstacle(p, p + 0.1, "forearm"))
    with pytest.raises(ValueError, match="p_obstacle_base"):
        controller.step(q_ready, Obstacle(p, [0.0, np.nan, 0.0], FOREARM))
    with pytest.raises(ValueError, match="obstacle must be"):
        controller.step(q_ready, (p, p))
