"""A short time-indexed history of joint states, so that a depth frame gets the joint vector
measured nearest its own timestamp (joint states are matched to frames by timestamp)."""

from __future__ import annotations

import bisect
from collections import deque
from collections.abc import Sequence

import numpy as np


class JointStateError(ValueError):
    """A joint state message that cannot be used; the message names the offending value."""


class JointHistory:
    """Full joint vectors in `joint_names` order, keyed by stamp (seconds).

    A message may carry a subset of the joints (Baxter publishes the grippers apart from the
    arms): it updates those joints of the newest vector. Vectors enter the history once every
    joint has been seen, or at once when `initial` gives a starting vector. Names in `ignored`
    (e.g. joints the URDF has as fixed) are dropped; any other name not in `joint_names` rejects
    the whole message."""

    def __init__(
        self,
        joint_names: Sequence[str],
        ignored: Sequence[str] = (),
        initial: np.ndarray | None = None,
        max_age_s: float = 1.0,
        max_entries: int = 1000,
    ):
        self.joint_names = tuple(joint_names)
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError(f"joint_names has duplicates: {list(self.joint_names)}")
        self._index = {name: i for i, name in enumerate(self.joint_names)}
        self._ignored = frozenset(ignored)
        if initial is None:
            self._current = np.full(len(self.joint_names), np.nan)
        else:
            self._current = np.array(initial, dtype=np.float64)
            if self._current.shape != (len(self.joint_names),):
                raise ValueError(f"initial must have shape ({len(self.joint_names)},), got {self._current.shape}")
        if max_age_s <= 0:
            raise ValueError(f"max_age_s must be > 0, got {max_age_s}")
        self.max_age_s = float(max_age_s)
        self._stamps: deque[float] = deque(maxlen=max_entries)
        self._vectors: deque[np.ndarray] = deque(maxlen=max_entries)

    def add(self, stamp: float, names: Sequence[str], positions: Sequence[float]) -> bool:
        """Merge one message; True when it produced a history entry (all joints known).
        Raises JointStateError for unknown names, a length mismatch, non-finite positions or a
        stamp older than the newest entry."""
        if len(names) != len(positions):
            raise JointStateError(f"joint state has {len(names)} names but {len(positions)} positions")
        unknown = [n for n in names if n not in self._index and n not in self._ignored]
        if unknown:
            raise JointStateError(
                f"joint state has unknown joints {unknown}; expected names from {list(self.joint_names)}"
            )
        if self._stamps and stamp < self._stamps[-1]:
            raise JointStateError(f"joint state stamp {stamp:.6f} is older than the newest one {self._stamps[-1]:.6f}")
        pairs = [(self._index[n], float(p)) for n, p in zip(names, positions) if n in self._index]
        bad = [(self.joint_names[i], p) for i, p in pairs if not np.isfinite(p)]
        if bad:
            raise JointStateError(f"joint state has non-finite positions {bad}")
        for i, p in pairs:
            self._current[i] = p
        if np.isnan(self._current).any():
            return False
        self._stamps.append(float(stamp))
        self._vectors.append(self._current.copy())
        while self._stamps[-1] - self._stamps[0] > self.max_age_s:
            self._stamps.popleft()
            self._vectors.popleft()
        return True

    def nearest(self, stamp: float, tolerance_s: float) -> tuple[float, np.ndarray] | None:
        """(stamp, joints) of the entry nearest `stamp`, or None when none is within tolerance_s."""
        if not self._stamps:
            return None
        stamps = list(self._stamps)
        i = bisect.bisect_left(stamps, stamp)
        candidates = [j for j in (i - 1, i) if 0 <= j < len(stamps)]
        best = min(candidates, key=lambda j: abs(stamps[j] - stamp))
        if abs(stamps[best] - stamp) > tolerance_s:
            return None
        return stamps[best], self._vectors[best].copy()

    def newest(self) -> tuple[float, np.ndarray] | None:
        """(stamp, joints) of the newest entry, or None before the first complete state."""
        if not self._stamps:
            return None
        return self._stamps[-1], self._vectors[-1].copy()
