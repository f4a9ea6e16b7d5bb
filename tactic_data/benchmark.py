"""Timing helpers shared by every ``tactic bench`` (median of repeated calls, percentiles)."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np


def time_calls(fn: Callable[[], object], repeats: int, warmup: int = 5) -> np.ndarray:
    """Wall time of each of ``repeats`` calls (after ``warmup``), in milliseconds."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = (time.perf_counter() - t0) * 1e3
    return out


def percentiles(ms: np.ndarray, prefix: str) -> dict[str, float]:
    return {f"{prefix}_p{p}_ms": round(float(np.percentile(ms, p)), 4) for p in (50, 90, 99)}
