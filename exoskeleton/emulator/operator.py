"""Where the emulated servos' shaft angles come from: a simulated operator moving the leader arm."""

from __future__ import annotations

import math
import threading
from typing import Callable, Protocol

import numpy as np


class OperatorSource(Protocol):
    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(angles rad, velocities rad/s) of every servo, in servo order, at time ``t_s``."""


class StreamedPose:
    """Angles streamed in by another thread (``set``); velocity from the last two updates."""

    def __init__(self, n: int, initial=None, stale_s: float = 0.05):
        self._lock = threading.Lock()
        self._q = np.zeros(n) if initial is None else np.asarray(initial, dtype=float).copy()
        self._dq = np.zeros(n)
        self._t: float | None = None
        self._stale_s = stale_s  # velocity is reported 0 once no update came for this long

    def set(self, angles, t_s: float) -> None:
        q = np.asarray(angles, dtype=float)
        if q.shape != self._q.shape or not np.all(np.isfinite(q)):
            raise ValueError(f"expected {self._q.shape[0]} finite angles, got {angles!r}")
        with self._lock:
            if self._t is not None and t_s > self._t:
                self._dq = (q - self._q) / (t_s - self._t)
            self._q, self._t = q.copy(), t_s

    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        with self._lock:
            moving = self._t is not None and t_s - self._t <= self._stale_s
            return self._q.copy(), (self._dq.copy() if moving else np.zeros_like(self._q))


class ScriptedTrajectory:
    """Angles from a function of time; velocity by central difference."""

    def __init__(self, fn: Callable[[float], np.ndarray], h: float = 1e-3):
        self.fn, self.h = fn, h

    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(self.fn(t_s), dtype=float)
        dq = (np.asarray(self.fn(t_s + self.h)) - np.asarray(self.fn(t_s - self.h))) / (2 * self.h)
        return q, dq


def sine_trajectory(center, amplitude: float = 0.3, period_s: float = 4.0) -> ScriptedTrajectory:
    """Every servo swings around ``center`` with a phase offset per joint (a simple scripted operator)."""
    c = np.asarray(center, dtype=float)
    phase = np.arange(c.shape[0]) * 0.7

    def fn(t: float) -> np.ndarray:
        return c + amplitude * np.sin(2 * math.pi * t / period_s + phase)

    return ScriptedTrajectory(fn)
