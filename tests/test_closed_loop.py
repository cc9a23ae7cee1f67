"""A short closed loop on the simulator (issue 5): the arm avoids an approaching hand while the
end-effector holds its position, and restores its pose after the hand has gone."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.closed_loop import ClosedLoop
from baxter_guard.closed_loop.loop import RESTORED_RAD, summarise
from baxter_guard.closed_loop.scenarios import Scenario
from baxter_guard.config import GuardConfig
from baxter_guard.sim.world import World

SHORT = Scenario("short_approach_and_leave", "a hand comes to 10 cm of the left forearm and leaves", "proposed",
                 duration_s=6.3, expect="restore", approach_gap_m=0.10, approach_start_s=1.3,
                 approach_duration_s=0.5, leave_at_s=2.3)


@pytest.fixture(scope="module")
def run_and_summary(baxter):
    config = GuardConfig()
    loop = ClosedLoop(World.create(baxter), config, SHORT, config.camera, with_wall=False)
    run = loop.run()
    return run, summarise(run, config), config


def test_the_arm_avoids_and_keeps_its_task(run_and_summary):
    run, summary, config = run_and_summary
    assert summary["max_joint_deviation_rad"] > 0.05  # it moved away
    assert summary["min_true_distance_m"] >= config.avoidance.critical_distance_m
    assert summary["max_end_effector_error_m"] < 0.005
    # Avoidance starts once the hand is inside d_o, not before (no phantom obstacles).
    d_o = config.avoidance.start_distance_m
    first_avoid = next(s for s in run.steps if s.avoiding["left"])
    assert first_avoid.true_distance["left"] is not None and first_avoid.true_distance["left"] < d_o
    assert not any(s.avoiding["right"] for s in run.steps)


def test_the_pose_is_restored_after_the_hand_leaves(run_and_summary):
    run, summary, _ = run_and_summary
    assert summary["expectation_met"] and summary["restore_time_s"] is not None
    # With K_r = 1/s the joint error decays as e^(-t): from ~0.18 rad to 0.01 rad in ~2.9 s.
    assert summary["restore_time_s"] < 3.5
    assert np.abs(run.steps[-1].q - run.q_start).max() < RESTORED_RAD
