"""The daemon's watchdog with a fake clock: each reason, the `changed` edge and recovery."""

from __future__ import annotations

import pytest

from baxter_guard.config import config_from_dict
from baxter_guard.daemon import Watchdog
from baxter_guard.daemon.watchdog import NO_FRAME, NO_JOINT_STATE, SOURCE_LOST


def test_fresh_inputs_are_not_stale_and_the_first_verdict_is_an_edge():
    dog = Watchdog()
    first = dog.update(0.0, joint_state_age=0.01, frames_behind=0, source_ok=True)
    assert (first.stale, first.reasons, first.changed) == (False, [], True)
    again = dog.update(0.03, joint_state_age=0.01, frames_behind=2, source_ok=True)
    assert (again.stale, again.changed) == (False, False)
    assert dog.stale_since is None


@pytest.mark.parametrize(
    "age, behind, ok, result_age, reason",
    [
        (None, 0, True, 0.0, NO_JOINT_STATE),
        (0.101, 0, True, 0.0, "newest joint state is 101 ms old (limit 100 ms)"),
        (0.0, 3, True, 0.0, "perception is 3 frames behind (limit 2)"),
        (0.0, 0, True, None, NO_FRAME),
        (0.0, 0, True, 0.101, "no frame processed for 101 ms (limit 100 ms)"),
        (0.0, 0, False, 0.0, SOURCE_LOST),
    ],
)
def test_each_reason_makes_it_stale(age, behind, ok, result_age, reason):
    dog = Watchdog(max_joint_age_s=0.1, max_frames_behind=2)
    dog.update(0.0, 0.0, 0, True)
    state = dog.update(1.0, age, behind, ok, result_age)
    assert state.stale and state.changed and state.reasons == [reason]
    assert dog.stale_since == 1.0


def test_reasons_accumulate_and_it_recovers_by_itself():
    dog = Watchdog()
    dog.update(0.0, 0.0, 0, True)
    stale = dog.update(0.2, 0.2, 5, False)
    assert stale.stale and stale.changed and len(stale.reasons) == 3
    still = dog.update(0.3, 0.3, 0, True)
    assert still.stale and not still.changed and len(still.reasons) == 1
    assert dog.stale_since == 0.2  # since the first stale update, not the latest
    back = dog.update(0.4, 0.005, 0, True)
    assert (back.stale, back.reasons, back.changed) == (False, [], True)
    assert not dog.update(0.5, 0.005, 0, True).changed


def test_result_age_limit_is_frames_behind_plus_one_periods():
    assert Watchdog(max_frames_behind=2, frame_period_s=1 / 30).max_result_age_s == pytest.approx(0.1)
    dog = Watchdog.from_config(
        config_from_dict({"camera": {"fps": 15}, "watchdog": {"max_frames_behind": 1, "max_joint_state_age_s": 0.2}})
    )
    assert (dog.max_result_age_s, dog.max_frames_behind, dog.max_joint_age_s) == (pytest.approx(2 / 15), 1, 0.2)
    dog.update(0.0, 0.0, 0, True, 0.0)
    assert not dog.update(0.1, 0.0, 0, True, 0.13).stale
    assert dog.update(0.2, 0.0, 0, True, 0.14).stale


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match="max_joint_age_s must be > 0, got 0"):
        Watchdog(max_joint_age_s=0)
    with pytest.raises(ValueError, match="max_frames_behind must be >= 0, got -1"):
        Watchdog(max_frames_behind=-1)
    with pytest.raises(ValueError, match="frame_period_s must be > 0, got 0"):
        Watchdog(frame_period_s=0)
