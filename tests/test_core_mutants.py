"""Rules of the C++ core that the mutation check (tools/mutation_check.py, docs/testing.md) found
untested through the pipeline, each checked against the analytic truth. The edge cases of single
stages are gtests (cpp/tests/test_stage_edges.cpp)."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.config import GuardConfig
from baxter_guard.guard import Guard
from baxter_guard.testing.analytic import KIND_OBSTACLE, true_arm_distance, visible_points
from scenes import T_CAMERA_BASE, joints, rendered

LEARNING_FRAMES = 20  # the robot alone: the sphere model learns (guard: learned after 10 updates)
FAR_GAP_M, NEAR_GAP_M = 0.15, 0.10  # a 5 cm step: below collision.jump_reset_m, so the filter does not restart


def approach(robot, conservative: bool):
    """The guard method over the robot alone, then the obstacle FAR_GAP_M above the left upper arm
    for 5 frames, then NEAR_GAP_M for one: (the last frame's left-arm result, its true distance in m)."""
    config = GuardConfig()
    config.collision.conservative = conservative
    _, _, empty = rendered(robot, config.camera, with_object=False, with_obstacle=False)
    _, _, far = rendered(robot, config.camera, gap_m=FAR_GAP_M, with_object=False)
    near_scene, _, near = rendered(robot, config.camera, gap_m=NEAR_GAP_M, with_object=False)
    truth_m = true_arm_distance(near_scene, 1, visible_points(near, config.camera, KIND_OBSTACLE))[0]
    guard = Guard(config, robot, T_camera_base=T_CAMERA_BASE)
    q = joints(robot)
    for i, depth in enumerate([empty.depth] * LEARNING_FRAMES + [far.depth] * 5 + [near.depth]):
        result = guard.step(depth, q, i / 30)
    return result.arms["left"], truth_m


def test_an_approaching_obstacle_is_reported_at_its_measured_distance_not_the_filtered_one(test_robot):
    """collision.conservative: the reported pair is the nearer of eq. 13's filtered pair and the raw
    one. The obstacle steps from 15 to 10 cm: the filtered point, 0.7 of the way back, is about 13.6
    cm from the arm; the raw one is at the true distance."""
    lagging, truth_m = approach(test_robot, conservative=False)
    assert truth_m == pytest.approx(NEAR_GAP_M, abs=0.002)
    assert lagging.distance_raw == pytest.approx(truth_m, abs=0.005)
    assert lagging.distance > truth_m + 0.02  # eq. 13's lag: the scene exercises the rule
    reported, _ = approach(test_robot, conservative=True)
    assert reported.distance == pytest.approx(reported.distance_raw, abs=1e-9)
    assert reported.distance == pytest.approx(truth_m, abs=0.005)
    np.testing.assert_allclose(reported.p_obstacle_camera, reported.p_obstacle_raw_camera, rtol=0, atol=1e-9)
    assert reported.distance < lagging.distance
