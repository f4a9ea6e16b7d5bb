"""A cyclictest-style probe of the host: is the machine itself able to keep a 1 ms wake-up?

Run as a separate process (``python -m tactic_data.stall_probe``) at a SCHED_FIFO priority above the loop it
watches, it sleeps 1 ms at a time and records every wake-up that comes later than ``threshold`` — time in which
the host ran nothing of ours (a hypervisor preempting the VM's CPUs, a non-preemptible kernel path). Being its
own process, it shares no interpreter lock or memory map with the loop, so a stall it sees is the machine's.
It prints the stalls as one JSON line when stdin closes (or after ``--seconds``).

:class:`StallProbe` starts and stops it from Python and tells which of a loop's late ticks fall in a stall.
"""

from __future__ import annotations

import argparse
import json
import select
import subprocess
import sys
import time


def probe(threshold_ms: float, priority: int, seconds: float) -> dict:
    from tactic_data.realtime import realtime_thread

    fifo = realtime_thread(priority, "stall probe") is not None
    threshold = int(threshold_ms * 1e6)
    end = time.monotonic_ns() + int(seconds * 1e9) if seconds > 0 else None
    stalls = []
    wakeups = 0
    prev = time.monotonic_ns()
    while True:
        if end is None:  # 1 ms sleep; stdin readable (closed, or a line) means stop
            if select.select([sys.stdin], [], [], 0.001)[0]:
                break
        else:
            time.sleep(0.001)
        now = time.monotonic_ns()
        wakeups += 1
        if now - prev > threshold:
            stalls.append([prev, now - prev])
        prev = now
        if end is not None and now >= end:
            break
    return {"fifo": fifo, "wakeups": wakeups, "threshold_ms": threshold_ms, "stalls": stalls,
            "cpu_s": time.process_time()}


class StallProbe:
    """Context manager: the probe process runs while the block runs; ``stalls`` is [(start_ns, length_ns)] on
    the monotonic clock (the same clock as ``time.monotonic_ns()`` here)."""

    def __init__(self, threshold_ms: float = 5.0, priority: int = 30):
        self.threshold_ms, self.priority = threshold_ms, min(int(priority), 99)
        self.stalls: list[tuple[int, int]] = []
        self.fifo = False
        self.wakeups = 0
        self.cpu_s = 0.0  # the probe's own CPU time (it counts among the caller's children)
        self._proc: subprocess.Popen | None = None

    def __enter__(self) -> "StallProbe":
        self._proc = subprocess.Popen([sys.executable, "-m", "tactic_data.stall_probe", "--threshold-ms",
                                       str(self.threshold_ms), "--priority", str(self.priority)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:  # the block failed: stop the probe, let that error through
            self._proc.kill()
            self._proc.communicate()
            return
        try:
            out, _ = self._proc.communicate(input="stop\n", timeout=30)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.communicate()
            raise RuntimeError("stall probe did not stop within 30 s (killed)") from None
        try:
            res = json.loads(out.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError) as e:
            raise RuntimeError(f"stall probe exited {self._proc.returncode} without a result") from e
        self.stalls = [tuple(s) for s in res["stalls"]]
        self.fifo, self.wakeups, self.cpu_s = res["fifo"], res["wakeups"], float(res.get("cpu_s", 0.0))

    def overlap_ns(self, start_ns: int, end_ns: int, min_ms: float = 0.0) -> int:
        """How much of the wall-clock interval [start_ns, end_ns] stalls of at least ``min_ms`` cover."""
        return sum(max(0, min(end_ns, s + d) - max(start_ns, s)) for s, d in self.stalls if d >= min_ms * 1e6)

    def explains(self, at_ns: int, late_ns: int, period_ns: int, min_ms: float = 5.0) -> bool:
        """A tick that started ``late_ns`` late at ``at_ns`` would have been on time (late by at most one
        period) without the host's stalls in its lateness window."""
        return late_ns - self.overlap_ns(at_ns - late_ns, at_ns, min_ms) <= period_ns

    def summary(self, min_ms: float = 10.0) -> dict:
        big = [d / 1e6 for _, d in self.stalls if d >= min_ms * 1e6]
        return {"probe_fifo": self.fifo, f"stalls_over_{min_ms:g}ms": len(big),
                "stall_max_ms": round(max((d / 1e6 for _, d in self.stalls), default=0.0), 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tactic_data.stall_probe", description=__doc__.split("\n\n")[0])
    ap.add_argument("--threshold-ms", type=float, default=5.0, help="report wake-ups later than this (default 5)")
    ap.add_argument("--priority", type=int, default=30, help="SCHED_FIFO priority (0: normal scheduling)")
    ap.add_argument("--seconds", type=float, default=0.0, help="stop after this long (0: when stdin closes)")
    a = ap.parse_args(argv)
    print(json.dumps(probe(a.threshold_ms, a.priority, a.seconds)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
