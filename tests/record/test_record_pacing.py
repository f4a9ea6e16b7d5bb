"""Pacing of the record loop: late ticks are counted as dropped and the clock re-anchors; source stamps
are made monotonic and never ahead of the simulation."""

from __future__ import annotations

import time

from tactic_data.record.pacing import Pacer, monotonic_samples

MS = 1_000_000


def test_a_tick_more_than_a_period_late_is_dropped_and_the_clock_reanchors():
    p = Pacer(25 * MS)
    p.start(0)
    p.tick_done(p.tick_started(0))  # on time
    time.sleep(0.08)  # a stall of three periods
    p.tick_done(p.tick_started(25 * MS))
    s = p.stats.summary()
    assert s["ticks"] == 2 and s["dropped_ticks"] == 1
    assert s["lateness_max_ms"] >= 50
    # re-anchored: the session is at the late tick's deadline again, the lost wall time is not made up
    assert abs(p.now() - 25 * MS) < 20 * MS
    assert {"lateness_p50_ms", "lateness_p99_ms", "lateness_p99_9_ms", "tick_work_p99_ms"} <= set(s)


def test_sleeps_inside_a_tick_are_not_counted_as_work():
    p = Pacer(25 * MS)
    p.start(0)
    started = p.tick_started(0)
    p.wait_until(20 * MS)
    p.tick_done(started)
    assert p.stats.work_ns[0] < 10 * MS  # ~20 ms asleep, almost no work


def test_source_stamps_are_clamped_to_the_present_and_strictly_increasing():
    samples = [(5, "a"), (5, "dup"), (3, "old"), (12, "b"), (40, "ahead"), (41, "ahead too")]
    out, last = monotonic_samples(samples, last_ns=4, now_ns=30)
    assert out == [(5, "a"), (12, "b"), (30, "ahead")] and last == 30
    out, last = monotonic_samples([(30, "x"), (31, "y")], last, now_ns=60)
    assert out == [(31, "y")] and last == 31
