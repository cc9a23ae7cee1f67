"""The daemon's watchdog with a fake clock: each reason, the `changed` edge and recovery."""

from __future__ import annotations

import pytest

from baxter_guard.daemon import Watchdog
from baxter_guard.daemon.watchdog import NO_JOINT_STATE, SOURCE_LOST


def test_fresh_inputs_are_not_stale_and_the_first_verdict_is_an_edge():
    dog = Watchdog()
    first = dog.update(0.0, joint_state_age=0.01, frames_behind=0, source_ok=True)
    assert (first.stale, first.reasons, first.changed) == (False, [], True)
    again = dog.update(0.03, joint_state_age=0.01, frames_behind=2, source_ok=True)
    assert (again.stale, again.changed) == (False, False)
    assert dog.stale_since is None


@pytest.mark.parametrize("age, behind, ok, reason", [
    (None, 0, True, NO_JOINT_STATE),
    (0.101, 0, True, "newest joint state is 101 ms old (limit 100 ms)"),
    (0.0, 3, True, "perception is 3 frames behind (limit 2)"),
    (0.0, 0, False, SOURCE_LOST),
])
def test_each_reason_makes_it_stale(age, behind, ok, reason):
    dog = Watchdog(max_joint_age_s=0.1, max_frames_behind=2)
    dog.update(0.0, 0.0, 0, True)
    state = dog.update(1.0, age, behind, ok)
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


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match="max_joint_age_s must be > 0, got 0"):
        Watchdog(max_joint_age_s=0)
    with pytest.raises(ValueError, match="max_frames_behind must be >= 0, got -1"):
        Watchdog(max_frames_behind=-1)
