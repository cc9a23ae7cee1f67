"""The daemon's once-a-second metrics: frame rate, per-frame latency percentiles (frame taken →
results published), dropped frames and rejected input messages."""

from __future__ import annotations

import numpy as np


class Metrics:
    """Collects latencies of one interval; `line` summarises and starts the next interval."""

    def __init__(self, start: float):
        self._start = float(start)
        self._latencies_ms: list[float] = []

    def frame(self, latency_s: float) -> None:
        self._latencies_ms.append(1000.0 * latency_s)

    def due(self, now: float, interval_s: float) -> bool:
        return now - self._start >= interval_s

    def line(self, now: float, dropped: int, rejected: dict[str, int], stale: bool) -> dict:
        """{fps, latency_ms_p50, latency_ms_p99 (None without frames), frames, dropped_frames,
        rejected (per input), rejected_total, stale}; resets the interval."""
        elapsed = max(now - self._start, 1e-9)
        lat = np.asarray(self._latencies_ms)
        line = {
            "fps": len(lat) / elapsed,
            "latency_ms_p50": float(np.percentile(lat, 50)) if len(lat) else None,
            "latency_ms_p99": float(np.percentile(lat, 99)) if len(lat) else None,
            "frames": len(lat),
            "dropped_frames": int(dropped),
            "rejected": dict(rejected),
            "rejected_total": int(sum(rejected.values())),
            "stale": bool(stale),
        }
        self._start, self._latencies_ms = float(now), []
        return line


def format_metrics(m: dict) -> str:
    """The human-readable metrics line."""
    latency = ("n/a" if m["latency_ms_p50"] is None
               else f"p50 {m['latency_ms_p50']:.1f} ms p99 {m['latency_ms_p99']:.1f} ms")
    return (f"{m['fps']:.1f} fps, latency {latency}, dropped {m['dropped_frames']}, "
            f"rejected {m['rejected_total']}{' (STALE)' if m['stale'] else ''}")
