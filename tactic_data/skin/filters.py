"""Streaming filters of the skin driver, run on each board's batch of new samples (channels last)."""

from __future__ import annotations

import math

import numpy as np


class MedianLowPass:
    """Causal median over ``window`` samples, then a first-order low-pass at ``cutoff_hz``.

    State carries across batches, so filtering a stream in pieces equals filtering it whole. The
    low-pass over a batch is one matrix product: y_n = (1-a)^(n+1) y_-1 + sum_k a (1-a)^(n-k) x_k.
    The state (``tail``: the last window-1 raw samples, ``y``: the newest output) is updated in place,
    so filters may share it: the driver runs one 22-channel filter whose state arrays the per-board
    filters see as column views, and uses whichever fits a tick.
    """

    def __init__(self, channels: int, window: int, cutoff_hz: float, sample_hz: float,
                 tail: np.ndarray | None = None, y: np.ndarray | None = None):
        if window < 1 or cutoff_hz <= 0 or sample_hz <= 0:
            raise ValueError("median window >= 1, cutoff and sample rate > 0 are required")
        self.window = window
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz / sample_hz)  # y += alpha * (x - y)
        self._tail = np.zeros((window - 1, channels)) if tail is None else tail  # (window-1, C)
        self._y = np.zeros(channels) if y is None else y  # low-pass state, (C,)
        if self._tail.shape != (window - 1, channels) or self._y.shape != (channels,):
            raise ValueError("filter state arrays do not match the window and channel count")
        self.started = False  # False until the first sample (which then seeds the state)
        self._mats: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.output: np.ndarray | None = None  # newest filtered sample, (C,) (a view of the state)

    def _matrices(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if n not in self._mats:
            a, r = self.alpha, 1.0 - self.alpha
            k = np.arange(n)
            diff = k[:, None] - k[None, :]
            M = np.where(diff >= 0, a * r ** np.maximum(diff, 0), 0.0)  # (n, n) lower triangular
            idx = k[:, None] + np.arange(self.window)[None, :]  # (n, window) median windows into [tail; x]
            self._mats[n] = (M, (r ** (k + 1))[:, None], idx)  # carry-over of the previous output, (n, 1)
        return self._mats[n]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(N, C) new raw samples -> (N, C) filtered."""
        n = x.shape[0]
        if n == 0:
            return x
        if not self.started:  # start-up: pretend the first sample has always been there
            self._tail[...] = x[:1]
            self._y[...] = x[0]
            self.started = True
        M, carry, idx = self._matrices(n)
        ext = np.concatenate([self._tail, x])  # (window-1 + N, C)
        med = np.sort(ext[idx], axis=1)[:, self.window // 2]  # (N, C)
        self._tail[...] = ext[n:]
        y = M @ med + carry * self._y
        self._y[...] = y[-1]
        self.output = self._y
        return y
