"""Pacing of the record loop: a late tick runs and the loop catches up on the wall clock; only a tick later
than the catch-up bound is dropped (the clock re-anchors); source stamps are made monotonic and never ahead
of the simulation."""

from __future__ import annotations

import time

import pytest

from tactic_data.record.pacing import Pacer, monotonic_samples

MS = 1_000_000


def _loop(p: Pacer, ticks: int, stall_at: int, stall_s: float) -> None:
    """A 25 ms loop as the recorder runs it (sleep to each deadline), with one stall before tick ``stall_at``."""
    for k in range(ticks):
        if k == stall_at:
            time.sleep(stall_s)
        p.wait_until(k * 25 * MS)
        p.tick_done(p.tick_started(k * 25 * MS))


def test_ticks_late_after_a_stall_are_caught_up_not_dropped():
    p = Pacer(25 * MS, catch_up_ns=250 * MS)
    p.start(0)
    t0 = time.monotonic()
    _loop(p, ticks=12, stall_at=2, stall_s=0.09)  # a 90 ms stall: ticks 2..5 start late
    s = p.stats.summary()
    assert s["ticks"] == 12 and s["dropped_ticks"] == 0
    assert 2 <= s["late_ticks"] <= 4 and s["lateness_max_ms"] >= 60
    # caught up: the session clock still runs with the wall clock (the 90 ms were not skipped)
    assert abs(p.now() / 1e9 - (time.monotonic() - t0)) < 0.005
    assert {"lateness_p50_ms", "lateness_p99_ms", "lateness_p99_9_ms", "tick_work_p99_ms"} <= set(s)


def test_a_stall_beyond_the_catch_up_bound_drops_and_the_clock_reanchors():
    p = Pacer(25 * MS, catch_up_ns=50 * MS)
    p.start(0)
    p.tick_done(p.tick_started(0))  # on time
    time.sleep(0.08)  # a stall of three periods, beyond the 50 ms bound
    p.tick_done(p.tick_started(25 * MS))
    s = p.stats.summary()
    late = p.stats.dropped_at[0][1]
    assert late >= 50 * MS and s["lateness_max_ms"] >= 50
    # the wall time skipped, in ticks: the late tick ran, the periods of the stall did not
    assert s["ticks"] == 2 and s["dropped_ticks"] == late // (25 * MS) >= 2 and s["late_ticks"] == 0
    # re-anchored: the session is at the late tick's deadline again, the lost wall time is not made up
    assert abs(p.now() - 25 * MS) < 20 * MS


def test_a_catch_up_bound_shorter_than_the_period_is_refused():
    with pytest.raises(ValueError, match="catch-up bound"):
        Pacer(25 * MS, catch_up_ns=10 * MS)


def test_sleeps_inside_a_tick_are_not_counted_as_work():
    p = Pacer(25 * MS)
    p.start(0)
    started = p.tick_started(0)
    p.wait_until(20 * MS)
    p.tick_done(started)
    assert p.stats.work_ns[0] < 10 * MS  # ~20 ms asleep, almost no work


def test_source_stamps_are_ordered_strictly_increasing_and_wait_for_the_simulation():
    pending: list = []
    samples = [(5, "a"), (5, "dup"), (3, "old"), (12, "b"), (40, "ahead"), (41, "ahead too")]
    out, last = monotonic_samples(samples, last_ns=4, now_ns=30, pending=pending)
    assert out == [(5, "a"), (12, "b")] and last == 12
    assert pending == [(40, "ahead"), (41, "ahead too")]  # stamped after the simulation's present: kept
    out, last = monotonic_samples([(30, "x"), (12, "repeat"), (50, "y")], last, now_ns=45, pending=pending)
    assert out == [(30, "x"), (40, "ahead"), (41, "ahead too")] and last == 41 and pending == [(50, "y")]
