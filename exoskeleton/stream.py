"""A background reader: the bus polled at a fixed rate, samples buffered with their timestamps.

    with ExoStream(bus, rate_hz=250) as stream:
        sample = stream.latest()        # newest ExoSample (check its age before using it)
        batch = stream.drain()          # every sample since the last drain, for the recorder

Failures are counted and kept (``health()``); they never produce a sample.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Callable

from exoskeleton.bus import ExoBus, ExoReadError, ExoSample

log = logging.getLogger(__name__)


@dataclass
class StreamHealth:
    samples: int = 0  # successful reads
    failures: int = 0  # reads that failed after every retry
    consecutive_failures: int = 0  # current failure streak (0 while healthy)
    last_error: str = ""  # message of the most recent failure
    last_ok_ns: int | None = None  # timestamp of the newest good sample
    diagnosis: dict | None = None  # per-servo ping results taken at the start of the current failure streak


class ExoStream:
    def __init__(self, bus: ExoBus, rate_hz: float = 250.0, buffer: int = 8192,
                 on_sample: Callable[[ExoSample], None] | None = None,
                 on_error: Callable[[ExoReadError], None] | None = None,
                 sleep: Callable[[float], None] = time.sleep):
        if rate_hz <= 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        self.bus, self.period = bus, 1.0 / rate_hz
        self.on_sample, self.on_error, self.sleep = on_sample, on_error, sleep
        self._buf: deque[ExoSample] = deque(maxlen=buffer)
        self._latest: ExoSample | None = None
        self._health = StreamHealth()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> "ExoStream":
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="exo-stream", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def __enter__(self) -> "ExoStream":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def latest(self) -> ExoSample | None:
        with self._lock:
            return self._latest

    def drain(self) -> list[ExoSample]:
        with self._lock:
            out = list(self._buf)
            self._buf.clear()
        return out

    def health(self) -> StreamHealth:
        with self._lock:
            return StreamHealth(**vars(self._health))

    def _loop(self) -> None:
        next_t = time.perf_counter()
        while not self._stop.is_set():
            try:
                sample = self.bus.read()
            except ExoReadError as exc:
                self._failed(exc)
            else:
                with self._lock:
                    self._latest = sample
                    self._buf.append(sample)
                    h = self._health
                    h.samples += 1
                    h.consecutive_failures = 0
                    h.diagnosis = None
                    h.last_ok_ns = sample.t_ns
                if self.on_sample:
                    self.on_sample(sample)
            next_t += self.period
            delay = next_t - time.perf_counter()
            if delay > 0:
                self.sleep(delay)
            elif delay < -4 * self.period:
                next_t = time.perf_counter()  # far behind (retries, a stall): resynchronise, no long burst
            # a little late (a late wake-up): read at once, so the average rate stays the configured one

    def _failed(self, exc: ExoReadError) -> None:
        first = self._health.consecutive_failures == 0
        diagnosis = self.bus.diagnose() if first and exc.kind == "timeout" else None
        with self._lock:
            h = self._health
            h.failures += 1
            h.consecutive_failures += 1
            h.last_error = str(exc)
            if diagnosis is not None:
                h.diagnosis = diagnosis
        if first:
            missing = [i for i, s in (diagnosis or {}).items() if s != "ok"]
            log.warning("%s%s", exc, f" (not answering PING: ids {missing})" if missing else "")
        if self.on_error:
            self.on_error(exc)
