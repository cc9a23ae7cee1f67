"""The robot-PC daemon: the per-frame loop, its frame sources and the safety watchdog."""

from .watchdog import Watchdog, WatchdogState

__all__ = ["Watchdog", "WatchdogState"]
