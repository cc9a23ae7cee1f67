"""The daemon's metrics line: rates and percentiles against hand-computed values on known samples."""

from __future__ import annotations

import numpy as np
import pytest

from baxter_guard.daemon.metrics import Metrics, format_metrics


def test_line_summarises_one_interval_and_starts_the_next():
    metrics = Metrics(10.0)
    latencies = np.linspace(0.030, 0.080, 20)
    for latency in latencies:
        metrics.frame(latency, latency / 2)
    assert not metrics.due(10.5, 1.0) and metrics.due(11.0, 1.0)
    line = metrics.line(12.0, dropped=4, rejected={"joint state": 2, "depth image": 1}, stale=False)
    assert line["fps"] == pytest.approx(10.0) and line["frames"] == 20
    # By hand: the 20 latencies are 30 + 50 i / 19 ms (i = 0 .. 19); the p-th percentile interpolates
    # linearly at rank p/100 * 19: p50 at rank 9.5 is 30 + 25 = 55 ms, p99 at rank 18.81 is
    # 30 + 50 * 18.81 / 19 = 79.5 ms; processing is half of each.
    assert line["latency_ms_p50"] == pytest.approx(55.0, abs=1e-9)
    assert line["latency_ms_p99"] == pytest.approx(79.5, abs=1e-9)
    assert line["processing_ms_p50"] == pytest.approx(27.5, abs=1e-9)
    assert line["processing_ms_p99"] == pytest.approx(39.75, abs=1e-9)
    assert line["processing_ms_max"] == pytest.approx(40.0, abs=1e-9)  # the slowest frame: 80 ms / 2
    assert (line["dropped_frames"], line["rejected_total"], line["stale"]) == (4, 3, False)
    text = format_metrics(line)
    assert text.startswith("10.0 fps, latency p50 55.0 ms p99 79.5 ms (processing p50 27.5 ms")
    assert text.endswith("dropped 4, rejected 3")

    empty = metrics.line(13.0, dropped=4, rejected={}, stale=True)  # the next interval has no frames
    assert empty["fps"] == 0.0 and empty["latency_ms_p50"] is None and empty["processing_ms_p99"] is None
    assert empty["processing_ms_max"] is None
    assert format_metrics(empty) == "0.0 fps, latency n/a (processing n/a), dropped 4, rejected 0 (STALE)"
