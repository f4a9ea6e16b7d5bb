"""Real-time pacing of the simulated session: sim time follows the wall clock; late ticks are caught up.

A tick that starts late (the host stalled the process, or a tick overran) still runs, at once, as do the ticks
after it until the loop is back on its 25 ms grid: every tick of the session happens, the simulation stays on
the wall clock and every stream keeps one clock. Only a stall longer than the catch-up bound drops ticks: the
session clock is re-anchored there (the simulation pauses for the lost wall time instead of racing through it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np


@dataclass
class TickStats:
    period_ns: int
    ticks: int = 0
    lateness_ns: list[int] = field(default_factory=list)  # start of each tick minus its deadline
    work_ns: list[int] = field(default_factory=list)  # busy time of each tick (its wall time less its sleeps)
    # ticks that started more than one period after their deadline and were caught up: (monotonic ns at start,
    # lateness ns) of each
    late_at: list[tuple[int, int]] = field(default_factory=list)
    # ticks later than the catch-up bound: the session clock was re-anchored there (wall time skipped)
    dropped_at: list[tuple[int, int]] = field(default_factory=list)

    @property
    def dropped(self) -> int:
        """Ticks' worth of wall time the session skipped where it re-anchored (a 1 s stall drops 40 ticks)."""
        return sum(max(late // self.period_ns, 1) for _, late in self.dropped_at)

    @property
    def late(self) -> int:
        return len(self.late_at)

    def summary(self) -> dict:
        late = np.asarray(self.lateness_ns or [0]) / 1e6
        work = np.asarray(self.work_ns or [0]) / 1e6
        out = {"ticks": self.ticks, "dropped_ticks": self.dropped, "late_ticks": self.late}
        for name, x in (("lateness", late), ("tick_work", work)):
            for q in (50, 90, 99, 99.9):
                out[f"{name}_p{q:g}_ms".replace(".", "_")] = round(float(np.percentile(x, q)), 3)
            out[f"{name}_max_ms"] = round(float(x.max()), 3)
        out["tick_budget_p99"] = round(out["tick_work_p99_ms"] / (self.period_ns / 1e6), 3)  # share of the period
        return out


class Pacer:
    """Maps session time (ns since ``start``) to the wall clock and sleeps until a session instant is due."""

    def __init__(self, period_ns: int, catch_up_ns: int | None = None):
        self.period_ns = period_ns
        # a tick at most this late is caught up; a later one re-anchors the clock (default: 10 periods)
        self.catch_up_ns = 10 * period_ns if catch_up_ns is None else int(catch_up_ns)
        if self.catch_up_ns < period_ns:
            raise ValueError(f"catch-up bound {self.catch_up_ns / 1e6:g} ms is shorter than the period "
                             f"{period_ns / 1e6:g} ms")
        self.wall0 = time.monotonic_ns()
        self.session0 = 0
        self.stats = TickStats(period_ns)
        self._slept = 0  # ns slept since the current tick started

    def start(self, session_ns: int) -> None:
        """Session instant ``session_ns`` is now."""
        self.wall0, self.session0 = time.monotonic_ns(), session_ns
        self.stats = TickStats(self.period_ns)

    def to_session(self, wall_ns: int) -> int:
        return self.session0 + (wall_ns - self.wall0)

    def now(self) -> int:
        return self.to_session(time.monotonic_ns())

    def wait_until(self, session_ns: int) -> None:
        delay = session_ns - self.now()
        if delay > 0:
            t = time.monotonic_ns()
            time.sleep(delay / 1e9)
            self._slept += time.monotonic_ns() - t

    def tick_started(self, deadline_ns: int) -> int:
        """Count the tick. A tick more than a period late is counted late and runs now (the next ones follow
        without sleeping until the loop is on time again); one later than the catch-up bound is dropped: the
        clock is re-anchored so that the session (sim) time is now again and the lost wall time is skipped."""
        late = self.now() - deadline_ns
        self.stats.ticks += 1
        self.stats.lateness_ns.append(max(late, 0))
        if late > self.catch_up_ns:
            self.stats.dropped_at.append((time.monotonic_ns(), late))
            self.wall0 += late
        elif late > self.period_ns:
            self.stats.late_at.append((time.monotonic_ns(), late))
        self._slept = 0
        return time.monotonic_ns()

    def tick_done(self, started_wall_ns: int) -> None:
        self.stats.work_ns.append(time.monotonic_ns() - started_wall_ns - self._slept)


def monotonic_samples(samples: list, last_ns: int, now_ns: int, pending: list) -> tuple[list, int]:
    """Samples a source's own thread stamped on the session clock, made fit for the log: in stamp order,
    strictly increasing after ``last_ns`` (repeats and stamps at or before it dropped), none after the
    simulation's present ``now_ns``: those wait in ``pending`` (updated in place) for a later call, as they do
    while the loop catches up after a stall. Each sample is a tuple whose first item is its stamp. Returns
    (samples to log, new last stamp)."""
    ready, later = [], []
    for s in sorted([*pending, *((int(x[0]), *x[1:]) for x in samples)], key=lambda x: x[0]):
        (ready if s[0] <= now_ns else later).append(s)
    pending[:] = later
    out = []
    for s in ready:
        if s[0] > last_ns:
            out.append(s)
            last_ns = s[0]
    return out, last_ns
