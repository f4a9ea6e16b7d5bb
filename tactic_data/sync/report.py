"""Per-stream timing report: measured rate, inferred drops, largest gap, jitter, age of the samples used."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass
class StreamReport:
    role: str
    rule: str  # latest | interpolate | missing
    samples: int  # samples of the stream inside the episode window
    nominal_hz: float  # configured native rate
    rate_hz: float  # measured: (samples - 1) / duration
    drops: int  # samples missing given the nominal period (gaps of k periods count k - 1)
    largest_gap_ms: float
    jitter_ms: float  # standard deviation of the inter-sample interval
    max_age_ms: float  # largest (tick - sample time) of a picked sample (latest) or bracket width (interpolate)
    max_gap_ms: float  # the configured bound
    ok: bool
    problem: str = ""

    def as_dict(self) -> dict:
        return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def stream_report(role: str, rule: str, stamps: np.ndarray, nominal_hz: float, max_gap_ms: float,
                  window: tuple[int, int], ages_ns: np.ndarray | None) -> StreamReport:
    """Timing figures of one stream over ``window`` = (first tick, last tick) in ns."""
    lo, hi = window
    # The samples that matter: those used by the grid, i.e. from the last one at/before the first tick on.
    start = max(int(np.searchsorted(stamps, lo, side="right")) - 1, 0)
    end = int(np.searchsorted(stamps, hi, side="right")) + 1
    s = stamps[start:end]
    period_ns = 1e9 / nominal_hz if nominal_hz > 0 else np.inf
    if len(s) >= 2:
        dt = np.diff(s).astype(np.float64)
        rate = (len(s) - 1) / ((s[-1] - s[0]) * 1e-9)
        drops = int(np.sum(np.maximum(np.rint(dt / period_ns) - 1, 0))) if np.isfinite(period_ns) else 0
        largest = float(dt.max() * 1e-6)
        jitter = float(dt.std() * 1e-6)
    else:
        rate, drops, largest, jitter = 0.0, 0, float((hi - lo) * 1e-6), 0.0
    max_age = float(ages_ns.max() * 1e-6) if ages_ns is not None and len(ages_ns) else 0.0
    ok = largest <= max_gap_ms
    problem = "" if ok else f"gap of {largest:.1f} ms exceeds the bound of {max_gap_ms:.1f} ms"
    return StreamReport(role, rule, int(len(s)), float(nominal_hz), float(rate), drops, largest, jitter, max_age,
                        float(max_gap_ms), ok, problem)
