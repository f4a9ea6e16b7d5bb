"""Streaming filters of the skin driver, run on each board's batch of new samples (channels last)."""

from __future__ import annotations

import math

import numpy as np


class MedianLowPass:
    """Causal median over ``window`` samples, then a first-order low-pass at ``cutoff_hz``.

    State carries across batches, so filtering a stream in pieces equals filtering it whole. The
    low-pass over a batch is one matrix product: y_n = (1-a)^(n+1) y_-1 + sum_k a (1-a)^(n-k) x_k.
    """

    def __init__(self, channels: int, window: int, cutoff_hz: float, sample_hz: float):
        if window < 1 or cutoff_hz <= 0 or sample_hz <= 0:
            raise ValueError("median window >= 1, cutoff and sample rate > 0 are required")
        self.window = window
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz / sample_hz)  # y += alpha * (x - y)
        self._tail: np.ndarray | None = None  # last window-1 raw samples, (window-1, C)
        self._y: np.ndarray | None = None  # low-pass state (newest output), (C,)
        self._mats: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.output: np.ndarray | None = None  # newest filtered sample, (C,)

    def _matrices(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        if n not in self._mats:
            a, r = self.alpha, 1.0 - self.alpha
            k = np.arange(n)
            diff = k[:, None] - k[None, :]
            M = np.where(diff >= 0, a * r ** np.maximum(diff, 0), 0.0)  # (n, n) lower triangular
            self._mats[n] = (M, r ** (k + 1))  # carry-over of the previous output, (n,)
        return self._mats[n]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(N, C) new raw samples -> (N, C) filtered."""
        n = x.shape[0]
        if n == 0:
            return x
        if self._tail is None:  # start-up: pretend the first sample has always been there
            self._tail = np.repeat(x[:1], self.window - 1, axis=0)
            self._y = x[0].astype(float)
        ext = np.concatenate([self._tail, x])  # (window-1 + N, C)
        idx = np.arange(n)[:, None] + np.arange(self.window)[None, :]  # (N, window)
        med = np.sort(ext[idx], axis=1)[:, self.window // 2]  # (N, C)
        self._tail = ext[n:]
        M, carry = self._matrices(n)
        y = M @ med + carry[:, None] * self._y[None, :]
        self._y = y[-1]
        self.output = self._y
        return y


class Ring:
    """The last ``size`` rows of a (N, C) stream (for taring and the inactive-channel check)."""

    def __init__(self, size: int, channels: int):
        self.buf = np.zeros((size, channels))
        self.count = 0  # rows ever written

    def extend(self, x: np.ndarray) -> None:
        n, size = x.shape[0], self.buf.shape[0]
        if n >= size:
            self.buf[:] = x[-size:]
        elif n:
            self.buf[:-n] = self.buf[n:]  # numpy copies overlapping slices correctly
            self.buf[-n:] = x
        self.count += n

    def last(self, n: int) -> np.ndarray:
        n = min(n, self.count, self.buf.shape[0])
        return self.buf[self.buf.shape[0] - n:]
