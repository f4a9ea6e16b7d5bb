"""Real-time pacing of the simulated session: sim time follows the wall clock, and late ticks are counted."""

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
    # ticks that started more than one period after their deadline: (monotonic ns at start, lateness ns) of each
    dropped_at: list[tuple[int, int]] = field(default_factory=list)

    @property
    def dropped(self) -> int:
        return len(self.dropped_at)

    def summary(self) -> dict:
        late = np.asarray(self.lateness_ns or [0]) / 1e6
        work = np.asarray(self.work_ns or [0]) / 1e6
        out = {"ticks": self.ticks, "dropped_ticks": self.dropped}
        for name, x in (("lateness", late), ("tick_work", work)):
            for q in (50, 90, 99, 99.9):
                out[f"{name}_p{q:g}_ms".replace(".", "_")] = round(float(np.percentile(x, q)), 3)
            out[f"{name}_max_ms"] = round(float(x.max()), 3)
        out["tick_budget_p99"] = round(out["tick_work_p99_ms"] / (self.period_ns / 1e6), 3)  # share of the period
        return out


class Pacer:
    """Maps session time (ns since ``start``) to the wall clock and sleeps until a session instant is due."""

    def __init__(self, period_ns: int):
        self.period_ns = period_ns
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
        """Count the tick; a tick more than a period late is dropped, and the clock is re-anchored so that
        the session (sim) time is now again (wall time lost in a stall is not made up)."""
        late = self.now() - deadline_ns
        self.stats.ticks += 1
        self.stats.lateness_ns.append(max(late, 0))
        if late > self.period_ns:
            self.stats.dropped_at.append((time.monotonic_ns(), late))
            self.wall0 += late
        self._slept = 0
        return time.monotonic_ns()

    def tick_done(self, started_wall_ns: int) -> None:
        self.stats.work_ns.append(time.monotonic_ns() - started_wall_ns - self._slept)


def monotonic_samples(samples: list, last_ns: int, now_ns: int) -> tuple[list, int]:
    """Samples a source's own thread stamped on the session clock, made fit for the log: none after the
    simulation's present ``now_ns`` (clamped: a re-anchored clock can map a sample ahead of it) and strictly
    increasing after ``last_ns`` (later repeats dropped). Each sample is a tuple whose first item is its
    stamp. Returns (samples kept, new last stamp)."""
    out = []
    for s in samples:
        t = min(int(s[0]), now_ns)
        if t <= last_ns:
            continue
        out.append((t, *s[1:]))
        last_ns = t
    return out, last_ns
