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
import os
import select
import subprocess
import sys
import time


def probe(threshold_ms: float, priority: int, seconds: float) -> dict:
    fifo = False
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            fifo = True
        except (PermissionError, OSError):
            pass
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
    return {"fifo": fifo, "wakeups": wakeups, "threshold_ms": threshold_ms, "stalls": stalls}


class StallProbe:
    """Context manager: the probe process runs while the block runs; ``stalls`` is [(start_ns, length_ns)] on
    the monotonic clock (the same clock as ``time.monotonic_ns()`` here)."""

    def __init__(self, threshold_ms: float = 5.0, priority: int = 30):
        self.threshold_ms, self.priority = threshold_ms, priority
        self.stalls: list[tuple[int, int]] = []
        self.fifo = False
        self.wakeups = 0
        self._proc: subprocess.Popen | None = None

    def __enter__(self) -> "StallProbe":
        self._proc = subprocess.Popen([sys.executable, "-m", "tactic_data.stall_probe", "--threshold-ms",
                                       str(self.threshold_ms), "--priority", str(self.priority)],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        return self

    def __exit__(self, *exc) -> None:
        out, _ = self._proc.communicate(input="stop\n", timeout=30)
        try:
            res = json.loads(out.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError):
            raise RuntimeError(f"stall probe exited {self._proc.returncode} without a result") from None
        self.stalls = [tuple(s) for s in res["stalls"]]
        self.fifo, self.wakeups = res["fifo"], res["wakeups"]

    def overlapping(self, start_ns: int, end_ns: int, min_ms: float = 0.0) -> bool:
        """Whether a stall of at least ``min_ms`` overlaps the wall-clock interval [start_ns, end_ns]."""
        return any(s < end_ns and s + d > start_ns and d >= min_ms * 1e6 for s, d in self.stalls)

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
