"""The daemon's once-a-second metrics: frame rate, per-frame latency percentiles (the frame's
stamp → its results published, on the wall clock both stamps use), processing-time percentiles
(frame in hand → results published), dropped frames and rejected input messages."""

from __future__ import annotations

import numpy as np


def _percentiles(values_ms: list[float], name: str) -> dict[str, float | None]:
    """{name_p50, name_p99} in ms; None without values."""
    a = np.asarray(values_ms)
    return {
        f"{name}_p50": float(np.percentile(a, 50)) if len(a) else None,
        f"{name}_p99": float(np.percentile(a, 99)) if len(a) else None,
    }


class Metrics:
    """Collects the per-frame times of one interval; `line` summarises and starts the next one."""

    def __init__(self, start: float):
        self._start = float(start)
        self._latencies_ms: list[float] = []
        self._processing_ms: list[float] = []

    def frame(self, latency_s: float, processing_s: float) -> None:
        """One published frame: latency_s from its stamp, processing_s from its arrival in the loop."""
        self._latencies_ms.append(1000.0 * latency_s)
        self._processing_ms.append(1000.0 * processing_s)

    def due(self, now: float, interval_s: float) -> bool:
        return now - self._start >= interval_s

    def line(self, now: float, dropped: int, rejected: dict[str, int], stale: bool) -> dict:
        """{fps, latency_ms_p50/_p99, processing_ms_p50/_p99/_max (None without frames), frames,
        dropped_frames, rejected (per input), rejected_total, stale}; resets the interval."""
        elapsed = max(now - self._start, 1e-9)
        line = {
            "fps": len(self._latencies_ms) / elapsed,
            **_percentiles(self._latencies_ms, "latency_ms"),
            **_percentiles(self._processing_ms, "processing_ms"),
            "processing_ms_max": max(self._processing_ms) if self._processing_ms else None,
            "frames": len(self._latencies_ms),
            "dropped_frames": int(dropped),
            "rejected": dict(rejected),
            "rejected_total": int(sum(rejected.values())),
            "stale": bool(stale),
        }
        self._start, self._latencies_ms, self._processing_ms = float(now), [], []
        return line


def format_metrics(m: dict) -> str:
    """The human-readable metrics line."""

    def pair(name: str) -> str:
        if m[f"{name}_p50"] is None:
            return "n/a"
        return f"p50 {m[f'{name}_p50']:.1f} ms p99 {m[f'{name}_p99']:.1f} ms"

    return (
        f"{m['fps']:.1f} fps, latency {pair('latency_ms')} (processing {pair('processing_ms')}), "
        f"dropped {m['dropped_frames']}, rejected {m['rejected_total']}{' (STALE)' if m['stale'] else ''}"
    )
