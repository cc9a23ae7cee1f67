"""Short closed loops on the simulator: an arm avoids an approaching hand while the end-effector
holds its position and restores its pose after the hand has gone; a hand at each arm at once; a
ball thrown past the left forearm. And the scenarios' obstacle paths against exact geometry."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.closed_loop import ClosedLoop
from baxter_guard.closed_loop.obstacles import HandApproach, ThrownBall, forearm_middle_base
from baxter_guard.closed_loop.scenarios import DEFAULT_METHOD, SCENARIOS, Scenario
from baxter_guard.closed_loop.simulation import RESTORED_RAD, obstacle_distances, summarise
from baxter_guard.config import GuardConfig
from baxter_guard.result import ARMS
from baxter_guard.sim.paths import GRAVITY_BASE
from baxter_guard.sim.world import LEFT, RIGHT, World

SHORT = Scenario(
    "short_approach_and_leave",
    "a hand comes to 10 cm of the left forearm and leaves",
    DEFAULT_METHOD,
    duration_s=6.3,
    expect=("restore",),
    obstacles=(HandApproach(gap_m=0.10, start_s=1.3, duration_s=0.5, leave_at_s=2.3),),
)
TWO_HANDS = SCENARIOS["two_hands"]
THROWN = SCENARIOS["thrown_object"]


@pytest.fixture(scope="module")
def world(baxter):
    return World.create(baxter)


def run_scenario(world: World, scenario: Scenario):
    config = GuardConfig()
    run = ClosedLoop(world, config, scenario, config.camera, with_wall=False).run()
    return run, summarise(run, config), config


@pytest.fixture(scope="module")
def run_and_summary(world):
    return run_scenario(world, SHORT)


@pytest.fixture(scope="module")
def two_hands(world):
    return run_scenario(world, TWO_HANDS)


@pytest.fixture(scope="module")
def thrown(world):
    return run_scenario(world, THROWN)


# How far below the truth a perceived distance may read where avoidance starts (sensor noise, the
# nearest measured point of the robot's sphere model): a rushing hand covers ~2 cm per control period.
PERCEPTION_MARGIN_M = 0.03


def assert_no_phantom_avoidance(run, config, arm: str, max_closing_mps: float = 1.0) -> None:
    """Avoidance on `arm` starts once an obstacle truly is, or is predicted by the law's lead to be,
    inside d_o of it (true distance − lead < d_o, up to the perception margin), not before: no
    phantom obstacles. The lead is lead_time_s · closing speed, the closing speed at most
    `max_closing_mps` (the obstacle's speed and the arm's own v_max: ~1 m/s for a rushing hand)."""
    d_o = config.avoidance.start_distance_m
    first_avoid = next((s for s in run.steps if s.avoiding[arm]), None)
    if first_avoid is not None:
        truth, lead = first_avoid.true_distance[arm], first_avoid.lead_m[arm]
        assert 0.0 <= lead <= config.avoidance.lead_time_s * max_closing_mps, (first_avoid.t, lead)
        assert truth is not None and truth - lead < d_o + PERCEPTION_MARGIN_M, (first_avoid.t, truth, lead)


def test_the_arm_avoids_and_keeps_its_task(run_and_summary):
    run, summary, config = run_and_summary
    assert summary["max_joint_deviation_rad"] > 0.05  # it moved away
    assert summary["min_true_distance_m"] >= config.avoidance.critical_distance_m
    assert summary["max_end_effector_error_m"] < 0.005
    assert_no_phantom_avoidance(run, config, "left")
    assert not any(s.avoiding["right"] for s in run.steps)


def test_the_pose_is_restored_after_the_hand_leaves(run_and_summary):
    run, summary, _ = run_and_summary
    assert summary["expectation_met"] and summary["restore_time_s"] is not None
    # With K_r = 1/s the joint error decays as e^(-t): from ~0.18 rad to 0.01 rad in ~2.9 s.
    assert summary["restore_time_s"] < 3.5
    assert np.abs(run.steps[-1].q - run.q_start).max() < RESTORED_RAD


def test_two_hands_stop_where_each_forearm_is_mirrored(world):
    """Each hand goes for its own forearm: at the end of the rush the palm is 5 mm into where
    that arm is (its gap to the arm's mesh about -5 mm) and far from the other arm; the right
    hand's path is the left's mirrored through the x-z plane, as the ready pose and meshes are."""
    q = world.ready()
    left, right = (motion.path(world) for motion in TWO_HANDS.obstacles)
    mirror = np.array([1.0, -1.0, 1.0])
    np.testing.assert_allclose(right.path.end_base, left.path.end_base * mirror, atol=1e-6)
    np.testing.assert_allclose(right.path.start_base, left.path.start_base * mirror, atol=1e-6)
    arrived = left.motion.start_s + left.motion.duration_s
    for path, own, other in ((left, LEFT, RIGHT), (right, RIGHT, LEFT)):
        palm = path.palm_base(arrived)
        np.testing.assert_allclose(palm, path.path.end_base, atol=1e-12)
        assert world.palm_gap(palm, own, q) == pytest.approx(-0.005, abs=0.004)
        assert world.palm_gap(palm, other, q) > 1.0
        # Before the rush the palm waits 0.35 m out along the approach direction.
        np.testing.assert_allclose(path.palm_base(0.0), path.path.start_base, atol=1e-12)
        assert path.gone_s is None
    assert TWO_HANDS.arms == ["left", "right"]


def test_each_arm_sees_the_nearest_of_all_obstacles(world):
    """The per-arm truth takes every obstacle body: with both hands in, each arm's distance is
    the one measured with its own hand alone (the other hand is > 1 m away), and no obstacle gives
    no distance."""
    q = world.ready()
    paths = [motion.path(world) for motion in TWO_HANDS.obstacles]
    t = 2.3
    obstacles = [body for path in paths for body in path.bodies(t)]
    bodies = world.meshes.bodies(q) + obstacles
    both = obstacle_distances(world, bodies, obstacles)
    for arm, path in zip(ARMS, paths):
        alone = obstacle_distances(world, world.meshes.bodies(q) + path.bodies(t), path.bodies(t))
        assert both[arm] == pytest.approx(alone[arm], abs=1e-12)
        assert both[arm] < 0.01
    none = obstacle_distances(world, world.meshes.bodies(q), [])
    assert none == {arm: None for arm in ARMS}


def test_thrown_ball_is_in_free_flight_and_passes_at_its_gap(world):
    """The ball's centre accelerates at g exactly; at nearest_s (a control period) it is 10 cm
    (sphere surface to the arm's mesh) from the left arm at the ready pose, the least gap of its
    flight sampled every millisecond; it is in the scene only from before_s before to after_s after."""
    q = world.ready()
    motion = THROWN.obstacles[0]
    assert isinstance(motion, ThrownBall)
    path = motion.path(world)
    h = 1e-3
    c0, c1, c2 = (path.centre_base(motion.nearest_s + k * h) for k in (-1, 0, 1))
    np.testing.assert_allclose((c2 - 2 * c1 + c0) / h**2, GRAVITY_BASE, atol=1e-6)
    assert np.linalg.norm(c2 - c0) / (2 * h) == pytest.approx(
        motion.speed_mps, abs=0.1
    )  # the pass point is a few ms away
    radius = 0.5 * motion.diameter_m
    assert world.sphere_gap(c1, radius, LEFT, q) == pytest.approx(0.10, abs=2e-4)
    times = np.arange(motion.nearest_s - motion.before_s, motion.nearest_s + motion.after_s, 1e-3)
    flight_gaps = [world.sphere_gap(path.centre_base(t), radius, LEFT, q) for t in times[::5]]
    assert min(flight_gaps) >= 0.10 - 2e-4
    assert path.bodies(motion.nearest_s - motion.before_s - 0.01) == []
    assert path.bodies(path.gone_s + 0.01) == []
    ball = path.bodies(motion.nearest_s)[0].mesh_base
    np.testing.assert_allclose(ball.extents, motion.diameter_m, atol=2e-3)
    # It passes outside the forearm (away from the body, +y) and comes from the front (+x).
    assert c1[1] > forearm_middle_base(world, "left", q)[1]
    assert path.centre_base(motion.nearest_s - motion.before_s)[0] > c1[0] + 1.0


def test_two_hands_both_arms_move_away_and_keep_their_tasks(two_hands):
    run, summary, config = two_hands
    for arm in ARMS:
        a = summary["arms"][arm]
        assert a["threatened"] and a["avoided"], arm
        assert a["max_joint_deviation_rad"] > 0.05, arm  # it moved away
        assert_no_phantom_avoidance(run, config, arm)
    assert summary["max_end_effector_error_m"] < 0.005


def test_two_hands_both_arms_keep_the_critical_distance(two_hands):
    """A hand rushing at each forearm (~0.6 m/s): with the 0.5 s lead and alpha = 0.75 while
    avoiding, each collision point moves away at up to 0.75 * v_max and both arms stay beyond d_c."""
    _, summary, config = two_hands
    for arm in ARMS:
        assert summary["arms"][arm]["min_true_distance_m"] >= config.avoidance.critical_distance_m, arm


def test_thrown_ball_keeps_d_c_and_the_pose_comes_back(thrown):
    """Physical: the ball passes 10 cm from the forearm at rest, so the arm (avoiding or not)
    keeps >= d_c; nothing comes near the right arm; the end-effectors hold; once the ball has gone
    the pose is restored (K_r = 1/s: a few tenths of a radian decay below 0.01 rad within 3.5 s)."""
    run, summary, config = thrown
    assert summary["arms"]["left"]["threatened"]
    assert summary["arms"]["left"]["min_true_distance_m"] >= config.avoidance.critical_distance_m
    assert not summary["arms"]["right"]["threatened"] and not summary["arms"]["right"]["avoided"]
    assert_no_phantom_avoidance(
        run, config, "left", max_closing_mps=THROWN.obstacles[0].speed_mps + config.avoidance.max_speed
    )
    assert summary["max_end_effector_error_m"] < 0.005
    assert summary["restore_time_s"] is not None and summary["restore_time_s"] < 3.5
    assert np.abs(run.steps[-1].q - run.q_start).max() < RESTORED_RAD


def test_thrown_ball_is_avoided_while_within_d_o(thrown):
    """The left arm avoids while the ball is within d_o of it, or at most two control periods
    (67 ms, the ball moves ~23 cm) after it first was."""
    run, summary, config = thrown
    d_o = config.avoidance.start_distance_m
    within = [
        i for i, s in enumerate(run.steps) if s.true_distance["left"] is not None and s.true_distance["left"] < d_o
    ]
    assert within
    assert any(run.steps[i].avoiding["left"] for i in range(within[0], within[-1] + 3))
    assert summary["arms"]["left"]["max_joint_deviation_rad"] > 0.01  # it moved
