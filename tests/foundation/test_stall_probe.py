"""The host stall probe: a separate process that measures 1 ms wake-ups and reports the late ones."""

from __future__ import annotations

import time

from tactic_data.stall_probe import StallProbe


def test_probe_runs_beside_the_caller_and_attributes_intervals():
    with StallProbe(threshold_ms=5.0, priority=0) as probe:
        time.sleep(0.5)
    assert probe.wakeups > 100  # ~1 per ms while it ran
    assert all(d > 5e6 for _, d in probe.stalls)
    probe.stalls = [(1_000_000_000, 30_000_000), (2_000_000_000, 6_000_000)]
    assert probe.overlap_ns(1_020_000_000, 1_040_000_000, min_ms=10) == 10_000_000
    assert probe.overlap_ns(1_040_000_000, 1_050_000_000, min_ms=10) == 0  # after the stall ended
    assert probe.overlap_ns(1_999_000_000, 2_001_000_000, min_ms=10) == 0  # one too short to count
    # a tick 40 ms late with 30 ms of it stalled would have been on time: the host's; 60 ms late is not
    assert probe.explains(1_040_000_000, 40_000_000, 25_000_000)
    assert not probe.explains(1_060_000_000, 60_000_000, 25_000_000)
    s = probe.summary(10.0)
    assert s["stalls_over_10ms"] == 1 and s["stall_max_ms"] == 30.0
