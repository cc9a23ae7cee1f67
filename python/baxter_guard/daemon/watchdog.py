"""The safety watchdog of the daemon: pure, clock-injected, no I/O. It is told
the ages of its inputs and says whether the guard's output is stale and why; it resumes by
itself once every input is back."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..config import GuardConfig

NO_JOINT_STATE = "no joint state received"
NO_FRAME = "no frame processed yet"
SOURCE_LOST = "frame source lost"


@dataclass(frozen=True)
class WatchdogState:
    """One verdict: `stale` with its `reasons` (empty when fresh); `changed` is True on the
    update where `stale` flipped (and on the very first update, so a start state is announced)."""

    stale: bool
    reasons: list[str] = field(default_factory=list)
    changed: bool = False


class Watchdog:
    """Stale when the newest joint state is older than max_joint_age_s, perception is more than
    max_frames_behind frames behind (that many frames skipped unprocessed, or no frame processed
    for more than max_frames_behind + 1 frame periods: a stuck read or step), or the frame source
    is not ok."""

    def __init__(self, max_joint_age_s: float = 0.1, max_frames_behind: int = 2, frame_period_s: float = 1 / 30):
        if max_joint_age_s <= 0:
            raise ValueError(f"max_joint_age_s must be > 0, got {max_joint_age_s}")
        if max_frames_behind < 0:
            raise ValueError(f"max_frames_behind must be >= 0, got {max_frames_behind}")
        if frame_period_s <= 0:
            raise ValueError(f"frame_period_s must be > 0, got {frame_period_s}")
        self.max_joint_age_s = float(max_joint_age_s)
        self.max_frames_behind = int(max_frames_behind)
        self.max_result_age_s = (self.max_frames_behind + 1) * float(frame_period_s)
        self._stale: bool | None = None  # None before the first update
        self._since: float | None = None

    @classmethod
    def from_config(cls, config: GuardConfig) -> Watchdog:
        """The limits of config.watchdog at the frame period of config.camera.fps."""
        w = config.watchdog
        return cls(w.max_joint_state_age_s, w.max_frames_behind, 1.0 / config.camera.fps)

    @property
    def stale_since(self) -> float | None:
        """The `now` of the update that made the output stale; None while fresh."""
        return self._since if self._stale else None

    def update(
        self,
        now: float,
        joint_state_age: float | None,
        frames_behind: int,
        source_ok: bool,
        result_age: float | None = 0.0,
    ) -> WatchdogState:
        """The verdict at time `now` (any monotonic clock, seconds): joint_state_age in seconds
        (None before the first joint state), frames_behind frames skipped since the last
        processed one, source_ok whether the frame source delivers, result_age seconds since
        the last frame was processed (None before the first)."""
        reasons = []
        if joint_state_age is None:
            reasons.append(NO_JOINT_STATE)
        elif joint_state_age > self.max_joint_age_s:
            reasons.append(
                f"newest joint state is {joint_state_age * 1000:.0f} ms old "
                f"(limit {self.max_joint_age_s * 1000:.0f} ms)"
            )
        if frames_behind > self.max_frames_behind:
            reasons.append(f"perception is {frames_behind} frames behind (limit {self.max_frames_behind})")
        if result_age is None:
            reasons.append(NO_FRAME)
        elif result_age > self.max_result_age_s:
            reasons.append(
                f"no frame processed for {result_age * 1000:.0f} ms (limit {self.max_result_age_s * 1000:.0f} ms)"
            )
        if not source_ok:
            reasons.append(SOURCE_LOST)
        stale = bool(reasons)
        changed = stale != self._stale
        if changed:
            self._since = float(now)
        self._stale = stale
        return WatchdogState(stale=stale, reasons=reasons, changed=changed)
